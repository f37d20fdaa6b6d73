// SplitMix64, the tests' seeded random stream: the same sequence on every platform and standard
// library (std::uniform_real_distribution is not), header-only, allocation-free.
#pragma once

#include <cstdint>

namespace cms::test {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) noexcept : s_(seed) {}
  std::uint64_t next() noexcept {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31U);
  }
  double u01() noexcept { return static_cast<double>(next() >> 11U) * 0x1.0p-53; }  //!< [0, 1)
  double uniform(double a, double b) noexcept { return a + (b - a) * u01(); }
  double sym(double a) noexcept { return uniform(-a, a); }
  bool chance(double p) noexcept { return u01() < p; }

 private:
  std::uint64_t s_;
};

}  // namespace cms::test
