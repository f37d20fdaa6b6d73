// The plant's delay model, p(t_k - d) over a fixed ring of position targets: one
// definition for the simulated drive (SimDrive) and the Smith predictor (IkController).
#pragma once

#include "cms/core/types.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace cms::core {

//! A delay d expressed in control periods: d / Ts = whole + frac, frac in [0, 1).
struct DelaySplit {
  double cycles = 0.0;     //!< d / Ts, snapped to a whole number within kDelaySnapCycles
  std::uint64_t whole = 0; //!< floor(cycles); 0 when it does not fit (fits = false)
  double frac = 0.0;       //!< cycles - whole; 0 = the delay falls on a sample
  bool fits = false;       //!< finite, >= 0 and at most max_cycles periods
};

//! A delay within this many cycles of a whole number is taken as that number:
//! 0.036 s / 0.012 s is not exactly 3 in binary, and a delay that is meant to be a
//! whole number of periods must return stored targets untouched.
inline constexpr double kDelaySnapCycles = 1e-9;

DelaySplit split_delay(double delay_s, double Ts_s, std::size_t max_cycles) noexcept;

//! target_j for the last N cycles, at j % N, and the delayed position read from them.
//! p(t) joins the targets by straight lines (a drive interpolates each increment at
//! constant speed over its period): p(t_j) = target_j, and p(t) = target_0 for t <= 0.
template <std::size_t N>
class TargetHistory {
 public:
  static_assert(N >= 2, "the interpolation needs two stored targets");
  //! Delays up to this many periods can be read back (both neighbours must be stored).
  static constexpr std::size_t kMaxDelayCycles = N - 2;

  void fill(const Vec6& q) noexcept { t_.fill(q); }
  void set(std::uint64_t j, const Vec6& q) noexcept { t_[j % N] = q; }
  const Vec6& at(std::uint64_t j) const noexcept { return t_[j % N]; }

  //! p(t_k - d) with d = split.whole + split.frac periods: between target_{j-1} and
  //! target_j, j = k - whole. With frac = 0 it is target_j itself, untouched by arithmetic.
  Vec6 delayed(std::uint64_t k, const DelaySplit& d) const noexcept {
    if (k < d.whole) return at(0);
    const std::uint64_t j = k - d.whole;
    if (d.frac == 0.0 || j == 0) return at(j);
    const Vec6& hi = at(j);
    return hi + d.frac * (at(j - 1) - hi);
  }

 private:
  std::array<Vec6, N> t_{};
};

}  // namespace cms::core
