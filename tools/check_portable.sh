#!/usr/bin/env bash
# Build tools/portable_check.cpp three ways and compare their answers problem by problem:
#   x86-64 with the AVX2 / AVX-512 copies (as the wheel is built here), x86-64 with the
#   portable baseline only (DUBTOUR_X86=0, as on any other CPU), and aarch64 (a real cross
#   compile, aarch64-linux-gnu-g++, run under qemu-aarch64), if those tools are installed
#   (Debian: apt-get install g++-aarch64-linux-gnu qemu-user).
#
#   tools/check_portable.sh [pairs] [tours]
#
# Same flags as CMakeLists.txt gives the module: C++17, -O3, -ffp-contract=off (no fused
# multiply-adds, which aarch64 compilers otherwise emit), -fno-math-errno, -Wall -Wextra.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
pairs=${1:-20000}
tours=${2:-3000}
flags=(-std=c++17 -O3 -ffp-contract=off -fno-math-errno -Wall -Wextra -Werror -Wno-psabi
       -I"$here/src/cpp/include")
common=("$here/tools/portable_check.cpp" "$here/src/cpp/tour_solver.cpp" "$here/src/cpp/tour_margin.cpp"
        "$here/src/cpp/simd/kernel_batch.cpp" "$here/src/cpp/simd/kernel_batch_baseline.cpp")

echo "x86-64 with AVX2 / AVX-512 copies"
objs=()
for f in kernel_batch_avx2:"-mavx2 -mfma" kernel_batch_avx512:"-mavx512f -mavx512dq -mavx512vl -mfma" \
         tour_tables_avx2:"-mavx2 -mno-fma" tour_tables_avx512:"-mavx512f -mavx512dq -mavx512vl"; do
    name=${f%%:*}; isa=${f#*:}
    # shellcheck disable=SC2086
    g++ "${flags[@]}" -DDUBTOUR_X86=1 $isa -c "$here/src/cpp/simd/$name.cpp" -o "$out/$name.o"
    objs+=("$out/$name.o")
done
g++ "${flags[@]}" -DDUBTOUR_X86=1 "${common[@]}" "${objs[@]}" -o "$out/x86" -pthread
"$out/x86" "$pairs" "$tours" > "$out/x86.txt"

echo "x86-64, portable baseline only"
g++ "${flags[@]}" -DDUBTOUR_X86=0 "${common[@]}" -o "$out/base" -pthread
"$out/base" "$pairs" "$tours" > "$out/base.txt"

files=("$out/x86.txt" "$out/base.txt")
if command -v aarch64-linux-gnu-g++ > /dev/null && command -v qemu-aarch64 > /dev/null; then
    echo "aarch64 (cross-compiled, run under qemu-aarch64)"
    aarch64-linux-gnu-g++ "${flags[@]}" -DDUBTOUR_X86=0 "${common[@]}" -o "$out/arm" \
        -static -pthread
    file -b "$out/arm" | cut -d, -f1-2
    qemu-aarch64 "$out/arm" "$pairs" "$tours" > "$out/arm.txt"
    files+=("$out/arm.txt")
else
    echo "aarch64: skipped (no aarch64-linux-gnu-g++ or qemu-aarch64)"
fi
python3 "$here/tools/compare_answers.py" "${files[@]}"
