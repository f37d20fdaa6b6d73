// Recorded trajectories (--reference FILE.csv), per docs/reference-stream.md:
// strict parsing with file:line:column diagnostics, linear interpolation at any time.
#pragma once

#include "outcome.hpp"
#include "reference_source.hpp"

#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace cms::app {

//! Header of the contract: the required columns, then the optional velocity columns.
inline constexpr std::array<std::string_view, 7> kRefColumns = {"t_s",      "R_m",       "alpha_rad", "z_m",
                                                                "roll_rad", "pitch_rad", "yaw_rad"};
inline constexpr std::array<std::string_view, 6> kRefRateColumns = {"dR_m_s",      "dalpha_rad_s", "dz_m_s",
                                                                    "droll_rad_s", "dpitch_rad_s", "dyaw_rad_s"};

class CsvTrajectory final : public ReferenceSource {
 public:
  //! Inside [t_first, t_last]: the linear interpolant; its rate is the given rate
  //! columns interpolated, or else the slope of the segment starting at or before t
  //! (0 at t_last itself). Before t_first: the first row held, rate 0 (a held pose
  //! does not move, whatever the file says its rate is). After t_last: the last row, rate 0.
  RefSample sample(double t_s) const override;

  std::size_t rows() const noexcept { return t_.size(); }
  double first_time_s() const noexcept { return t_.front(); }
  double last_time_s() const noexcept { return t_.back(); }
  bool has_rate_columns() const noexcept { return !rd_dot_.empty(); }

 private:
  friend Outcome<CsvTrajectory> parse_reference_csv(std::string_view text, std::string_view name);
  CsvTrajectory() = default;

  std::vector<double> t_;
  std::vector<core::Vec6> r_d_;
  std::vector<core::Vec6> rd_dot_;  //!< empty when the file has no rate columns
};

//! Parse CSV text; `name` is used in messages ("name:line:column: ...").
Outcome<CsvTrajectory> parse_reference_csv(std::string_view text, std::string_view name);
//! Read and parse a file.
Outcome<CsvTrajectory> load_reference_csv(const std::string& path);

}  // namespace cms::app
