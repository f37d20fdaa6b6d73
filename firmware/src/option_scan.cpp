// The option scanner of option_scan.hpp: one set of rules and messages for every
// subcommand, so `cms-ik simulate` and `cms-ik run` refuse bad input alike.
#include "option_scan.hpp"

#include "text_cat.hpp"

#include <set>

namespace cms::app {

const OptionSpec* find_option(std::span<const OptionSpec> specs, std::string_view name) {
  for (const OptionSpec& o : specs) {
    if (o.name == name) return &o;
  }
  return nullptr;
}

Outcome<std::vector<ScannedOption>> scan_options(std::span<const std::string_view> args,
                                                 std::span<const OptionSpec> specs) {
  std::vector<ScannedOption> out;
  std::set<std::string_view> seen;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view arg = args[i];
    if (arg == "-h") {
      out.push_back({"--help", {}});
      continue;
    }
    if (arg.substr(0, 2) != "--") {
      return fail(cat("unexpected argument '", arg, "', expected an option starting with --"));
    }
    const std::size_t eq = arg.find('=');
    const std::string_view name = arg.substr(0, eq);
    const OptionSpec* spec = find_option(specs, name);
    if (spec == nullptr) return fail(cat("unknown option '", name, "'"));
    if (!seen.insert(spec->name).second) return fail(cat(name, " given more than once"));
    std::string_view value;
    if (spec->metavar.empty()) {
      if (eq != std::string_view::npos) return fail(cat(name, " takes no value"));
    } else if (eq != std::string_view::npos) {
      value = arg.substr(eq + 1);
    } else if (i + 1 < args.size() && args[i + 1].substr(0, 2) != "--") {
      value = args[++i];
    } else {
      return fail(cat(name, " needs a value, expected ", name, " ", spec->metavar));
    }
    out.push_back({spec->name, value});
  }
  return out;
}

std::string help_line(std::span<const OptionSpec> specs, std::string_view name, const std::string& text) {
  const OptionSpec* o = find_option(specs, name);
  std::string head = "  ";
  head += name;
  if (o != nullptr && !o->metavar.empty()) {
    head += ' ';
    head += o->metavar;
  }
  constexpr std::size_t kCol = 26;
  if (head.size() < kCol) {
    head.append(kCol - head.size(), ' ');
  } else {
    head += '\n';
    head.append(kCol, ' ');
  }
  std::string out = head;
  for (const char c : text) {
    out += c;
    if (c == '\n') out.append(kCol, ' ');
  }
  out += '\n';
  return out;
}

}  // namespace cms::app
