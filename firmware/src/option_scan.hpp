// Command-line scanning shared by the subcommands: --name VALUE or --name=VALUE,
// flags without values, each option at most once, -h as --help.
#pragma once

#include "outcome.hpp"

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cms::app {

//! One option a subcommand accepts; `metavar` empty for flags.
struct OptionSpec {
  std::string_view name;
  std::string_view metavar;
};

struct ScannedOption {
  std::string_view name;   //!< as in the table, e.g. "--duration"
  std::string_view value;  //!< empty for flags
};

//! nullptr when `name` is not in the table.
const OptionSpec* find_option(std::span<const OptionSpec> specs, std::string_view name);

//! One line of a --help text: "  --opt METAVAR" (METAVAR from the table) padded to the
//! text column, then `text`, its continuation lines indented to that column.
std::string help_line(std::span<const OptionSpec> specs, std::string_view name, const std::string& text);

//! Splits `args` into table options, in order. The failure message is the bare
//! reason ("unknown option '--x'"); callers add their command's prefix.
Outcome<std::vector<ScannedOption>> scan_options(std::span<const std::string_view> args,
                                                 std::span<const OptionSpec> specs);

}  // namespace cms::app
