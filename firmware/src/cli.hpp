// The command line of cms-ik: `--help`, `--version` and `simulate [options]`.
// Hand-rolled parsing; every mistake is one line on stderr and exit code 2.
#pragma once

#include "outcome.hpp"
#include "simulate_command.hpp"

#include <cstdio>
#include <span>
#include <string>
#include <string_view>

namespace cms::app {

//! Parse the arguments after `simulate`. Checks values (ranges, scenario names)
//! but touches no file; the joint limits (which --config may change) are
//! checked by run_simulate_command.
Outcome<SimulateOptions> parse_simulate_options(std::span<const std::string_view> args);

std::string main_help();
std::string simulate_help();

//! The whole program: args exclude argv[0]. Returns the process exit code.
int run_cli(std::span<const std::string_view> args, std::FILE* out, std::FILE* err);

}  // namespace cms::app
