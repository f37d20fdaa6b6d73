// cms-ik entry point: hands the arguments to the CLI and turns anything
// unexpected (out of memory) into a one-line message instead of a crash.
#include "cli.hpp"

#include <cstdio>
#include <exception>
#include <string_view>
#include <vector>

int main(int argc, char** argv) {
  try {
    const std::vector<std::string_view> args(argv + 1, argv + argc);
    return cms::app::run_cli(args, stdout, stderr);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cms-ik: internal error: %s\n", e.what());
    return cms::app::kExitRunFailed;
  }
}
