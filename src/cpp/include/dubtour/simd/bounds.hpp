// Error bounds of the block kernel's approximations, shared by the kernel (math.hpp) and the
// bindings that let the tests check them (tests/test_core_simd.py).
#pragma once

namespace dubtour::simd {

// |vsincos(h) - (sin h, cos h)| for |h| <= 1e5, absolute.
constexpr double kSinCosErr = 2.5e-16;
// |vatan2(y, x) - atan2(y, x)|, absolute (the octant steps round on top of the polynomial).
constexpr double kAtan2Err = 1.0e-15;
// |vacos(c) - acos(c)| for |c| <= 1, absolute: atan2 of a root with ~1.5 ulp of its own error.
constexpr double kAcosErr = 1.5e-15;
// Headings beyond this go to the scalar kernel (the reduction is exact only below it).
constexpr double kHeadingMax = 1e5;

}  // namespace dubtour::simd
