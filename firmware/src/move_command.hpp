// `cms-ik move`: a time-synchronised, jerk-limited joint-space move to a configured pose or to
// given joint angles, run on the loop of `cms-ik run` (drives, delay, log, summary, signals).
#pragma once

#include <cstdio>
#include <span>
#include <string>
#include <string_view>

namespace cms::app {

std::string move_help();

//! `cms-ik move ARGS`: returns the process exit code.
int run_move_cli(std::span<const std::string_view> args, std::FILE* out, std::FILE* err);

}  // namespace cms::app
