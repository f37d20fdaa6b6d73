// The configuration file of cms-ik (JSON, SI units, one key per AppConfig field):
// loading, validation shared by files and command-line overrides, and the exact dump.
#pragma once

#include "app_config.hpp"
#include "outcome.hpp"

#include <optional>
#include <string>
#include <string_view>

namespace cms::app {

//! Reads FILE, parses it on top of the built-in AppConfig{} (a key the file
//! leaves out keeps its built-in value; an unknown key is an error) and
//! validates the result. Messages start with "config FILE: ".
Outcome<AppConfig> load_config(const std::string& path);

//! load_config() on text; `source` stands for the file name in messages.
Outcome<AppConfig> parse_config(std::string_view text, std::string_view source);

//! What `--config FILE` means for every command: the built-in configuration
//! when no file is given, else load_config(*path). Call this once at start-up,
//! before anything moves; on failure print error() and exit kExitUsage.
Outcome<AppConfig> effective_config(const std::optional<std::string>& path);

//! Every key of the format, numbers in shortest round-trip form, so that
//! parse_config(dump_config(c)) reproduces c bit for bit. Ends with a newline.
std::string dump_config(const AppConfig& c);

//! Every value rule of the format, first failure only, e.g.
//! "key 'ik.epsilon' = -0.1: must be > 0". Run it again after applying
//! command-line overrides to a loaded configuration.
Outcome<Done> validate(const AppConfig& c);

//! Bitwise equality of every field (doubles compared by their bits, so -0.0
//! differs from 0.0): what "the same configuration" means for the round trip.
bool identical(const AppConfig& a, const AppConfig& b);

}  // namespace cms::app
