// The split of a delay into whole and fractional control periods (delay_line.hpp).
#include "cms/core/delay_line.hpp"

#include <cmath>

namespace cms::core {

DelaySplit split_delay(double delay_s, double Ts_s, std::size_t max_cycles) noexcept {
  DelaySplit d;
  if (!(std::isfinite(delay_s) && delay_s >= 0.0 && std::isfinite(Ts_s) && Ts_s > 0.0)) return d;
  d.cycles = delay_s / Ts_s;
  const double nearest = std::round(d.cycles);
  if (std::fabs(d.cycles - nearest) <= kDelaySnapCycles) d.cycles = nearest;
  if (!(d.cycles <= static_cast<double>(max_cycles))) return d;
  const double whole = std::floor(d.cycles);
  d.whole = static_cast<std::uint64_t>(whole);
  d.frac = d.cycles - whole;
  d.fits = true;
  return d;
}

}  // namespace cms::core
