// Builds the loop's CycleReference from the run options: a scenario or a CSV file
// through SampledReference today, the live UDP stream behind the same interface next.
#pragma once

#include "app_config.hpp"
#include "outcome.hpp"
#include "reference_source.hpp"
#include "rt/cycle_reference.hpp"
#include "rt/run_options.hpp"

#include <memory>
#include <optional>
#include <string>

namespace cms::app {

struct RunReference {
  std::unique_ptr<ReferenceSource> source;  //!< the sampled source behind `cycle`, if any (declared first: outlives it)
  std::unique_ptr<CycleReference> cycle;    //!< what the loop calls every cycle
  core::Vec6 q_start_rad = core::Vec6::Zero();
  std::optional<double> default_duration_s;  //!< none: the run lasts until it is stopped
  std::string kind;                          //!< "scenario", "csv", ...
  std::string scenario;                      //!< for the summary
  std::string reference_file;
};

//! Everything is loaded and checked here, before anything moves; a problem is
//! a one-line message (without the "cms-ik run: " prefix).
Outcome<RunReference> make_run_reference(const RunOptions& o, const AppConfig& cfg);

}  // namespace cms::app
