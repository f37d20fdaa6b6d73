// `cms-ik config`: print the effective configuration (--dump) or check a file
// (--check) without running anything; exit codes as for every subcommand.
#pragma once

#include <cstdio>
#include <span>
#include <string>
#include <string_view>

namespace cms::app {

std::string config_help();

//! args exclude "config". Returns the process exit code.
int run_config_command(std::span<const std::string_view> args, std::FILE* out, std::FILE* err);

}  // namespace cms::app
