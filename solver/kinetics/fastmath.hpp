#pragma once
// Branch-free exp / log / log1p that the compiler can inline and vectorise in the batch
// kernels (glibc's scalar calls cannot be vectorised without -ffast-math). Accuracy: a few
// ulp over the ranges the kinetics use (tests/solver/kinetics/test_fastmath.cpp checks <= 4 ulp
// against libm). Preconditions: finite arguments; exp is clamped to [-708, 709] (results
// below ~3e-308 are returned as that); log/log1p need a normal positive 1 + x.
#include <algorithm>
#include <bit>
#include <cstdint>

namespace lpbf::kinetics::fastmath {

inline double exp(double x) {
  x = std::min(std::max(x, -708.0), 709.0);
  constexpr double kShifter = 6755399441055744.0;  // 1.5 * 2^52: rounds to an integer in the low bits
  constexpr double kLn2Hi = 0x1.62e42fefa3800p-1, kLn2Lo = 0x1.ef35793c76730p-45;
  double kd = x * 1.4426950408889634 + kShifter;
  const std::uint64_t ki = std::bit_cast<std::uint64_t>(kd);  // k in the low bits (two's complement)
  kd -= kShifter;
  const double r = (x - kd * kLn2Hi) - kd * kLn2Lo;  // |r| <= ln2/2
  // Taylor to r^13: truncation < 0.3466^14/14! = 4e-18
  double p = 1.0 / 6227020800.0;
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  p = p * r + 1.0;
  return std::bit_cast<double>(std::bit_cast<std::uint64_t>(p) + (ki << 52));
}

inline double log(double x) {
  constexpr std::uint64_t kSqrtHalf = 0x3fe6a09e667f3bcd, kOne = 0x3ff0000000000000;
  constexpr double kLn2Hi = 0x1.62e42fefa3800p-1, kLn2Lo = 0x1.ef35793c76730p-45;
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  // biased exponent of x / sqrt(0.5), in [1, 2047] for normal x > 0 (unsigned arithmetic:
  // the vector units have no 64-bit arithmetic shift)
  const std::uint64_t eb = (bits - kSqrtHalf + kOne) >> 52;
  const double m = std::bit_cast<double>(bits - ((eb - 1023) << 52));  // in [sqrt(0.5), sqrt(2))
  const double e = std::bit_cast<double>(eb | 0x4330000000000000) - 4503599627370496.0 - 1023.0;
  const double s = (m - 1.0) / (m + 1.0);  // |s| <= 0.1716
  const double z = s * s;
  // log m = 2 atanh(s) = 2 s sum z^k / (2k + 1), to z^10: truncation < 2 s z^11 / 23 = 1e-17 s
  double q = 1.0 / 21.0;
  q = q * z + 1.0 / 19.0;
  q = q * z + 1.0 / 17.0;
  q = q * z + 1.0 / 15.0;
  q = q * z + 1.0 / 13.0;
  q = q * z + 1.0 / 11.0;
  q = q * z + 1.0 / 9.0;
  q = q * z + 1.0 / 7.0;
  q = q * z + 1.0 / 5.0;
  q = q * z + 1.0 / 3.0;
  const double log_m = 2.0 * s + 2.0 * s * z * q;
  return e * kLn2Hi + (log_m + e * kLn2Lo);
}

// log(1 + x) with the rounding of 1 + x corrected (exact to a few ulp also for tiny x).
inline double log1p(double x) {
  const double u = 1.0 + x;
  return log(u) - ((u - 1.0) - x) / u;
}

}  // namespace lpbf::kinetics::fastmath
