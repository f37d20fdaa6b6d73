// `cms-ik run`: the command line of the real-time loop (parsing, --help) and its
// entry point; the run itself is rt/run_session.cpp.
#pragma once

#include "outcome.hpp"
#include "rt/run_options.hpp"

#include <cstdio>
#include <span>
#include <string>
#include <string_view>

namespace cms::app {

//! Parse the arguments after `run`. Checks values and combinations, touches no file.
Outcome<RunOptions> parse_run_options(std::span<const std::string_view> args);

std::string run_help();

//! The longest delay model the predictor's target history can replay (core::kMaxPredictorDelayCycles).
double max_predictor_delay_s();

//! Runs the session of `o`, prints its error (through `message`, which may reword it for another
//! subcommand; null: as it is) and, unless --quiet, its summary; returns the exit code.
int run_and_print(const RunOptions& o, std::FILE* out, std::FILE* err, std::string (*message)(std::string) = nullptr);

//! `cms-ik run ARGS`: returns the process exit code.
int run_run_cli(std::span<const std::string_view> args, std::FILE* out, std::FILE* err);

}  // namespace cms::app
