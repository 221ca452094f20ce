// The batch driver: which block kernel runs (chosen once per process), and the scalar kernel
// for the tail of a slice and for the lanes a block flags. Compiled for the baseline only.
#include <cstdlib>
#include <cstring>

#include "dubtour/kernel.hpp"
#include "dubtour/simd/batch.hpp"

namespace dubtour::simd {

namespace {

double scalar_pair(const double* a, const double* b, double r, unsigned bits) {
    return pair_shortest(Pose::of(a[0], a[1], a[2]), Pose::of(b[0], b[1], b[2]), r,
                         WordSet{static_cast<std::uint8_t>(bits)}) *
           r;
}

constexpr const char* kNames[] = {"scalar", "baseline", "avx2", "avx512"};

Level detect_or_env() {
    Level best = Level::scalar;
    for (Level l : supported_levels()) best = l;
    const char* env = std::getenv("DUBTOUR_SIMD");
    Level want;
    if (!env || !*env || !parse_level(env, want)) return best;
    while (!supported(want)) want = static_cast<Level>(static_cast<int>(want) - 1);
    return want;
}

}  // namespace

const char* level_name(Level level) { return kNames[static_cast<int>(level)]; }

bool parse_level(const char* name, Level& level) {
    for (int i = 0; i < 4; ++i)
        if (std::strcmp(name, kNames[i]) == 0) {
            level = static_cast<Level>(i);
            return true;
        }
    return false;
}

bool supported(Level level) {
    switch (level) {
        case Level::scalar:
        case Level::baseline: return true;  // SSE2 is part of x86-64
#if DUBTOUR_X86
        case Level::avx2: return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
        case Level::avx512:
            return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
                   __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("fma");
#else
        case Level::avx2:
        case Level::avx512: return false;  // not built (CMakeLists.txt: DUBTOUR_X86_LEVELS)
#endif
    }
    return false;
}

std::vector<Level> supported_levels() {
    std::vector<Level> out;
    for (int i = 0; i < 4; ++i)
        if (supported(static_cast<Level>(i))) out.push_back(static_cast<Level>(i));
    return out;
}

Level active_level() {
    static const Level level = detect_or_env();
    return level;
}

void shortest(const Rows& rows, unsigned bits, double* out, std::size_t lo, std::size_t hi,
              Level level, unsigned char* redone) {
    std::size_t i = lo;
    // the blocks load rows of three contiguous doubles (or one row for all) and radii one
    // after the other (or one for all); other strides take the scalar kernel
    const bool packed = (rows.s0 == 0 || rows.s0 == 3) && (rows.s1 == 0 || rows.s1 == 3) &&
                        rows.sr <= 1;
    if (level != Level::scalar && packed && hi - lo >= 8) {
        const std::size_t blocks = (hi - lo) / 8;
        const Rows at{rows.q0 + lo * rows.s0, rows.s0, rows.q1 + lo * rows.s1, rows.s1,
                      rows.r + lo * rows.sr, rows.sr};
        unsigned char* marks = redone ? redone + lo : nullptr;
        switch (level) {
#if DUBTOUR_X86
            case Level::avx512:
                shortest_blocks_avx512(at, bits, out + lo, blocks, scalar_pair, marks);
                break;
            case Level::avx2:
                shortest_blocks_avx2(at, bits, out + lo, blocks, scalar_pair, marks);
                break;
#endif
            default: shortest_blocks_baseline(at, bits, out + lo, blocks, scalar_pair, marks);
        }
        i = lo + 8 * blocks;
    }
    for (; i < hi; ++i)
        out[i] = scalar_pair(rows.q0 + i * rows.s0, rows.q1 + i * rows.s1, rows.r[i * rows.sr],
                             bits);
}

void math(Level level, int fn, const double* x, const double* y, double* out, std::size_t n) {
    switch (level) {
#if DUBTOUR_X86
        case Level::avx512: math_avx512(fn, x, y, out, n); break;
        case Level::avx2: math_avx2(fn, x, y, out, n); break;
#endif
        default: math_baseline(fn, x, y, out, n);
    }
}

}  // namespace dubtour::simd
