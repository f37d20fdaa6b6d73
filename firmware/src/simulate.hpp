// The offline simulator: the IK cycle in closed loop with the ideal joint model
// (1) q_{k+1} = q_k + Ts u_k, as fast as possible and fully deterministic.
#pragma once

#include "reference_source.hpp"
#include "run_log.hpp"
#include "run_summary.hpp"

#include "cms/core/robot_model.hpp"

#include <cstdint>

namespace cms::app {

struct SimulationSetup {
  core::ControllerConfig cfg;
  const ReferenceSource* reference = nullptr;
  core::Vec6 q_start_rad = core::Vec6::Zero();
  double duration_s = 0.0;
};

//! Cycles k = 0..N-1 at t_k = k Ts, with N the smallest count whose commands
//! cover [0, duration) (a duration that is a whole number of cycles, up to
//! rounding of the division, gets exactly that number).
std::uint64_t cycle_count(double duration_s, double Ts_s) noexcept;

//! Runs the loop; each cycle's row goes to `log` when given. Only the ik_step
//! call itself is timed (steady_clock, into the summary); the log carries no time
//! measurements, so it is bit-identical from run to run.
RunFigures simulate(const SimulationSetup& setup, RunLogWriter* log);

}  // namespace cms::app
