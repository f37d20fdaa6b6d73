// The run summary of shared/design/log-format.md: figures accumulated cycle by
// cycle, written as JSON for tools and printed as a short block for a person.
#pragma once

#include "outcome.hpp"

#include "cms/core/ik_step.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace cms::app {

//! Tolerance of the constraint checks: rounding only, 1e-12 relative to the
//! bound (and at least 1e-12 absolute, for bounds at or near 0).
inline constexpr double kConstraintRelTol = 1e-12;
inline double constraint_tol(double bound) noexcept { return kConstraintRelTol * std::fmax(std::fabs(bound), 1.0); }

//! What was run, filled in by whoever sets the run up.
struct RunInfo {
  std::string tool = "cms-ik simulate";   //!< the subcommand that ran, first field of the summary
  std::string compute_what = "ik_step";   //!< what compute_us timed (cms-ik run: the whole cycle)
  std::string scenario;        //!< empty when the reference came from a file
  std::string reference_file;  //!< empty for a scenario
  bool compensation = true;
  core::ScalingPolicy scaling = core::ScalingPolicy::IncrementScaling;
  double Ts_s = 0.0;
  core::Vec6 q_start_rad = core::Vec6::Zero();
  std::string log_file;
  std::string summary_file;
};

struct LockEvent {
  int joint = 0;                    //!< 1-based
  double onset_s = 0.0;             //!< first cycle with the joint locked
  std::optional<double> release_s;  //!< first cycle with it free again; none if locked at the end
};

//! Cycles whose command broke a constraint (4), counted from what was sent.
struct ConstraintViolations {
  std::uint64_t position = 0;      //!< q_{k+1} = q_k + Ts u_k outside [q_min, q_max]
  std::uint64_t velocity = 0;      //!< |u_k| > qd_max
  std::uint64_t acceleration = 0;  //!< |u_k - u_{k-1}| > Ts qdd_max
};

struct ComputeStats {
  double median_us = 0.0;
  double p99_us = 0.0;
  double max_us = 0.0;
};

struct RunFigures {
  std::uint64_t cycles = 0;
  double duration_s = 0.0;  //!< cycles * Ts: the time the commands cover
  std::string exit_reason = "completed";
  ConstraintViolations violations;
  double max_primary_error_rad = 0.0;  //!< max |wrapped r_d - r| over roll and pitch
  double min_sigma_P = 0.0;
  double min_sigma_S = 0.0;
  double min_sigma_T = 0.0;
  std::vector<LockEvent> lock_events;
  ComputeStats compute;
  std::uint64_t ref_rejected_samples = 0;
  std::array<std::uint64_t, 32> status_bit_cycles{};  //!< cycles with status bit i set
  core::Vec6 final_q_rad = core::Vec6::Zero();        //!< q after the last command
  core::Vec6 final_u_rad_s = core::Vec6::Zero();      //!< last command
};

struct RunSummary {
  RunInfo info;
  RunFigures figures;
  //! Further top-level fields (key, JSON value text), appended after the common ones:
  //! cms-ik run's timing, drive and reference-input figures.
  std::vector<std::pair<std::string, std::string>> extra_fields;
};

//! Folds cycles into RunFigures; the only state kept per cycle is the compute time.
class SummaryAccumulator {
 public:
  SummaryAccumulator(const core::RobotModel& robot, double Ts_s, std::size_t expected_cycles);
  //! One cycle: the command before it, what ik_step returned, the pose it leads to
  //! and the measured compute time of the ik_step call.
  void add(double t_s, const core::Vec6& u_prev, const core::IkOutput& out, const core::Vec6& q_next,
           double compute_us);
  RunFigures finish() const;

 private:
  const core::RobotModel& robot_;
  double Ts_s_;
  RunFigures fig_;
  core::JointMask locked_ = 0;
  std::array<std::size_t, core::kJoints> open_event_{};  //!< index into lock_events while locked
  std::vector<double> compute_us_;
};

//! The summary as JSON text (hand-written: keys in a fixed order, numbers %.17g, non-finite as null).
std::string summary_json(const RunSummary& s);
Outcome<Done> write_summary_json(const RunSummary& s, const std::string& path);
//! The same figures for a person (degrees, microseconds).
void print_summary(const RunSummary& s, std::FILE* out);

}  // namespace cms::app
