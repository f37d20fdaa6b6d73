// One `cms-ik run` from parsed options to exit code: checks, real-time setup,
// drive, reference, log writer thread, the loop, and the summary.
#pragma once

#include "rt/rt_summary.hpp"
#include "rt/run_options.hpp"
#include "simulate_command.hpp"

#include <cstdio>
#include <optional>

namespace cms::app {

struct RunResult {
  CommandResult command;       //!< exit code, one-line error, common summary
  std::optional<RtReport> rt;  //!< present when the loop ran
};

//! Input problems are found before anything moves (kExitUsage); a mandatory
//! real-time step that fails gives kExitRealtimeSetup, also before anything
//! moves. Warnings (optional real-time steps that failed) go to `warn`.
RunResult run_session(const RunOptions& o, std::FILE* warn);

}  // namespace cms::app
