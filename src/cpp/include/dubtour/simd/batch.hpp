// The batch shortest-length driver with run-time CPU dispatch.
//
// The block kernel (block.hpp) is compiled three times, for AVX-512 (F, DQ, VL), AVX2 with FMA,
// and the x86-64 baseline (SSE2), each in its own translation unit with its own -m flags
// (src/cpp/simd/kernel_batch_*.cpp; the flags are set per source file in CMakeLists.txt, the
// rest of the module is built for the baseline). The level is chosen once per process from
// __builtin_cpu_supports, or forced by the environment variable DUBTOUR_SIMD=avx512|avx2|
// baseline|scalar (a level the CPU lacks falls back to the best one below it; another value is
// ignored). _core.shortest(..., simd=NAME) picks one per call instead. "scalar" is the
// reference: pair_shortest of kernel.hpp for every pair, as single-pair callers use it.
// The touring solver (tour_solver.cpp) reads the same level to choose between its baseline and
// AVX2 copies of the search (the AVX2 copy where the level is avx2 or above).
#pragma once

#include <cstddef>
#include <vector>

namespace dubtour::simd {

enum class Level : int { scalar = 0, baseline = 1, avx2 = 2, avx512 = 3 };

const char* level_name(Level level);
// The level of this name, false for an unknown name.
bool parse_level(const char* name, Level& level);
// Whether this CPU (and its operating system) runs the level's instructions.
bool supported(Level level);
// Every level this CPU runs, lowest first.
std::vector<Level> supported_levels();
// The level in use: DUBTOUR_SIMD if set, else the best supported; decided on the first call.
Level active_level();

// Strided rows of the pairs: pair i is q0 + i s0 (x, y, h), q1 + i s1, radius r[i sr]; a step
// of 0 uses one row for every pair. The block kernels read steps of 3 or 0 (radii: 1 or 0);
// any other step is served by the scalar kernel.
struct Rows {
    const double* q0;
    std::size_t s0;
    const double* q1;
    std::size_t s1;
    const double* r;
    std::size_t sr;
};

// The scaled shortest length over the allowed words (bits, one per word in Word order) of
// pairs [lo, hi) into out[lo, hi): full blocks of eight by the level's block kernel, the rest
// (and the lanes a block flags) by the scalar kernel.
// redone, if given, gets a 1 at every pair of a block that the scalar kernel recomputed (a
// diagnostic: how often the block kernel's flags fire).
void shortest(const Rows& rows, unsigned bits, double* out, std::size_t lo, std::size_t hi,
              Level level, unsigned char* redone = nullptr);

// The per-ISA block kernels: `blocks` blocks of eight pairs from the start of the rows.
using ScalarPair = double (*)(const double* q0, const double* q1, double r, unsigned bits);
void shortest_blocks_baseline(const Rows& rows, unsigned bits, double* out, std::size_t blocks,
                              ScalarPair scalar, unsigned char* redone);
void shortest_blocks_avx2(const Rows& rows, unsigned bits, double* out, std::size_t blocks,
                          ScalarPair scalar, unsigned char* redone);
void shortest_blocks_avx512(const Rows& rows, unsigned bits, double* out, std::size_t blocks,
                            ScalarPair scalar, unsigned char* redone);

// The block kernel's sin, cos, atan2 and acos over arrays (tests of their error bounds).
void math_baseline(int fn, const double* x, const double* y, double* out, std::size_t n);
void math_avx2(int fn, const double* x, const double* y, double* out, std::size_t n);
void math_avx512(int fn, const double* x, const double* y, double* out, std::size_t n);
void math(Level level, int fn, const double* x, const double* y, double* out, std::size_t n);

}  // namespace dubtour::simd
