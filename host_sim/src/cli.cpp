// cms-host-sim's option parser: strict numbers (whole field, locale-independent),
// node-IDs resolved against --node-base after all options are read.
#include "cms/host_sim/cli.hpp"

#include "cms/core/robot_model.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <set>
#include <tuple>
#include <vector>

namespace cms::host_sim {
namespace {

struct Spec {
  std::string_view name;
  bool takes_value;
  bool repeatable;
};

constexpr Spec kSpecs[] = {
    {"--iface", true, false},          {"--start-deg", true, false},   {"--delay", true, false},
    {"--node-base", true, false},      {"--drop-tpdo", true, false},   {"--seed", true, false},
    {"--delay-tpdo-ms", true, false},  {"--no-heartbeat", true, true}, {"--emcy", true, true},
    {"--silent-at", true, false},      {"--no-boot", true, true},      {"--sdo-abort", true, true},
    {"--no-limit-fault", false, false}, {"--velocity-margin", true, false}, {"--units", true, true},
    {"--log", true, false},            {"--ready-file", true, false},  {"--exit-after-idle", true, false},
    {"--quiet", false, false},         {"--help", false, false},       {"--priority", true, false},
    {"--sync-watchdog-periods", true, false}, {"--stop-tpdo", true, true}, {"--max-drop-burst", true, false},
    {"--silent-node", true, true},     {"--fault-statusword", true, true}, {"--duplicate-tpdo", true, false},
    {"--reorder-tpdo", true, false},   {"--lag-joint", true, true},
};

const Spec* find_spec(std::string_view name) {
  for (const Spec& s : kSpecs) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::optional<double> number(std::string_view s) {
  double v = 0.0;
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || p != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<std::uint64_t> whole(std::string_view s) {
  std::uint64_t v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || p != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<std::int64_t> signed_whole(std::string_view s) {
  std::int64_t v = 0;
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || p != s.data() + s.size()) return std::nullopt;
  return v;
}

//! CANopen numbers (object index, EMCY and abort codes) are hexadecimal; "0x" optional.
std::optional<std::uint64_t> hex(std::string_view s) {
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) s.remove_prefix(2);
  std::uint64_t v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 16);
  if (s.empty() || ec != std::errc{} || p != s.data() + s.size()) return std::nullopt;
  return v;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
  std::vector<std::string_view> parts;
  for (;;) {
    const std::size_t at = s.find(sep);
    parts.push_back(s.substr(0, at));
    if (at == std::string_view::npos) return parts;
    s.remove_prefix(at + 1);
  }
}

std::string bad(std::string_view option, std::string_view value, std::string_view expected) {
  std::string m(option);
  m += ": '";
  m += value;
  m += "': expected ";
  m += expected;
  return m;
}

//! --lag-joint J@T[:TAU]: J is a joint 1..6 (the plant's numbering, so --node-base does not
//! apply), T and TAU seconds >= 0; TAU defaults to 0 (stuck).
struct JointLag {
  int joint;  //!< 0-based
  double t_s;
  double tau_s;
};
std::optional<JointLag> joint_lag(std::string_view v) {
  const std::size_t at = v.find('@');
  if (at == std::string_view::npos) return std::nullopt;
  const auto j = whole(v.substr(0, at));
  std::string_view rest = v.substr(at + 1);
  std::optional<double> tau = 0.0;
  const std::size_t colon = rest.find(':');
  if (colon != std::string_view::npos) {
    tau = number(rest.substr(colon + 1));
    rest = rest.substr(0, colon);
  }
  const auto t = number(rest);
  if (!j || *j < 1 || *j > static_cast<std::uint64_t>(kNodes) || !t || *t < 0.0 || !tau || *tau < 0.0) {
    return std::nullopt;
  }
  return JointLag{static_cast<int>(*j) - 1, *t, *tau};
}

//! Node references keep the node-ID until --node-base is known.
struct NodeAt {
  std::uint64_t node;
  double t_s;
  std::uint16_t code;
};
struct NodeIndex {
  std::uint64_t node;
  std::uint16_t index;
  std::uint32_t code;
};
struct NodeUnits {
  std::uint64_t node;
  hal::canopen::JointUnits units;
};

}  // namespace

std::string cli_help() {
  return R"(cms-host-sim: the robot controller without a robot. Six simulated CiA 402 drives in
cyclic synchronous position mode on a CAN bus, speaking the protocol of docs/can-protocol.md:
boot-up, heartbeats, NMT, expedited SDO, the CiA 402 state machine, SYNC -> TPDO1 with the
SimDrive plant (the same model as `cms-ik run --drive sim`), drive-side protection, the SYNC
watchdog, and seeded fault injection.

usage: cms-host-sim --iface IFACE [options]

  --iface IFACE            CAN interface (SocketCAN), e.g. vcan0 (required)
  --start-deg A1,..,A6     start position in degrees (default: the paper's q0 0,-90,70,0,20,0)
  --delay S                structural delay of the plant in seconds, 0 allowed (default 0.04)
  --node-base N            joint i is node N+i-1 (default 1; nodes must stay within 1..126)
  --velocity-margin F      a step beyond Ts*qd_max*(1+F) faults the drive (default 0.05)
  --units NODE:CPR[:SIGN[:OFFSET]]
                           position units of one node: counts per rad, sign +1/-1, zero
                           offset in counts (default 1000000:1:0); repeatable
  --no-limit-fault         a target beyond a limit is followed and logged, not faulted
  --sync-watchdog-periods N
                           quick stop after N interpolation periods without SYNC (default 3,
                           the protocol's)

fault injection (T = seconds after the first SYNC; NODE = node-ID; INDEX, CODE hexadecimal):
  --drop-tpdo FRACTION     drop each TPDO1 with this probability, 0..1 (default 0)
  --seed N                 seed of the drop decisions (default 1; same seed, same drops)
  --max-drop-burst N       with --drop-tpdo: never drop more than N TPDO1 of one node in a
                           row, N >= 1 (default: no limit); a drop that would exceed it is
                           skipped and the frame sent, so fewer are dropped than asked (the
                           summary tells how many). Independent drops of 0.1 miss 3 in a
                           row, the protocol's bus fault, once per ~1000 cycles and node
  --delay-tpdo-ms MS[@T]   send every TPDO1 MS milliseconds after its SYNC, 0..1000 (default 0);
                           with @T only from T on
  --no-heartbeat NODE@T    NODE stops heartbeating at T; repeatable
  --stop-tpdo NODE@T       NODE sends no TPDO1 from T on (heartbeats and the rest go on);
                           repeatable, once per node
  --emcy NODE@T[:CODE]     NODE raises EMCY CODE at T and goes to fault (default CODE FF00);
                           repeatable
  --silent-at T            from T on no node sends any frame
  --silent-node NODE@T     NODE sends no frame at all from T seconds after POWER-ON on (0: not
                           even its boot-up); it still runs, unheard; repeatable
  --fault-statusword NODE@T
                           NODE goes to fault at T without an EMCY: only the statusword 0x0008
                           of its TPDO1 shows it; repeatable
  --lag-joint J@T[:TAU]    joint J (1..6, not a node-ID) stops following its targets at T: from
                           then on it follows them only through a first-order lag of time
                           constant TAU seconds (default 0: it sticks where it is), and its
                           TPDO1 report where it is (a following fault); repeatable, once per
                           joint
  --duplicate-tpdo FRACTION
                           each TPDO1 is sent twice, back to back, with this probability
  --reorder-tpdo FRACTION  with this probability per SYNC the TPDO1 go out in reverse node
                           order, and per node and SYNC its TPDO1 is held back and sent after
                           the next SYNC, before that SYNC's own (never two SYNCs in a row)
  --no-boot NODE           NODE never boots: no boot-up, heartbeat or SDO answer; repeatable
  --sdo-abort NODE:INDEX[:CODE]
                           NODE answers every SDO write to INDEX with abort CODE (default
                           06020000); repeatable

running:
  --log FILE               CSV: one row per SYNC (targets, positions, CiA 402 states) and
                           one per event (boot-up, NMT, SDO writes, faults, EMCYs)
  --ready-file FILE        written once the socket is open and the boot-up frames are sent
  --exit-after-idle S      exit S seconds after the last SYNC, once one was seen
  --priority N             run under SCHED_FIFO priority N (1..99) with memory locked, so the
                           drives answer a SYNC at once on a loaded or single-CPU machine (needs
                           root or CAP_SYS_NICE; exits 1 if refused)
  --quiet                  do not print events; the summary at exit is still printed
  --help, -h               this text

Exits 0 on SIGINT/SIGTERM or --exit-after-idle, after printing a summary (SYNCs, RPDOs,
TPDOs sent and dropped, faults); 1 if the CAN interface cannot be opened or fails; 2 on
bad options.
)";
}

std::string bus_open_error(std::string_view why) {
  std::string m(why);
  // hal's hint names cms-ik's CAN-less mode; cms-host-sim has none.
  constexpr std::string_view kHint = "--drive sim";
  const std::size_t hint = m.find(kHint);
  if (hint == std::string::npos) return m;
  std::size_t from = m.rfind(" or use ", hint);
  if (from == std::string::npos) from = m.rfind("; ", hint);
  if (from == std::string::npos) from = hint;
  m.erase(from, hint + kHint.size() - from);
  m += " (cms-host-sim needs a SocketCAN interface such as vcan0; tests/vcan/vcan-env.sh provides one";
  m += " in User-Mode Linux)";
  return m;
}

CliParse parse_cli(std::span<const std::string_view> args) {
  CliParse out;
  CliOptions& o = out.options;
  o.robot = sim_robot_config(core::paper_default(), core::paper_q0());
  std::set<std::string_view> seen;
  std::vector<NodeAt> no_heartbeat, emcy, stop_tpdo, silent_node, fault_statusword;
  std::vector<std::uint64_t> no_boot;
  std::vector<NodeIndex> sdo_abort;
  std::vector<NodeUnits> units;
  std::optional<double> silent_at;
  const auto fail = [&out](std::string msg) {
    out.ok = false;
    out.error = std::move(msg);
    return out;
  };
  // NODE@T, with the code after ':' for --emcy.
  const auto node_at = [](std::string_view v, bool with_code, NodeAt& r) {
    const std::size_t at = v.find('@');
    if (at == std::string_view::npos) return false;
    const auto node = whole(v.substr(0, at));
    std::string_view rest = v.substr(at + 1);
    r.code = hal::canopen::kEmcyInjected;
    if (with_code) {
      const std::size_t colon = rest.find(':');
      if (colon != std::string_view::npos) {
        const auto code = hex(rest.substr(colon + 1));
        if (!code || *code == 0 || *code > 0xFFFF) return false;
        r.code = static_cast<std::uint16_t>(*code);
        rest = rest.substr(0, colon);
      }
    }
    const auto t = number(rest);
    if (!node || !t || *t < 0.0) return false;
    r.node = *node;
    r.t_s = *t;
    return true;
  };

  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view name = args[i];
    std::optional<std::string_view> value;
    if (name == "-h") name = "--help";
    const std::size_t eq = name.find('=');
    if (name.starts_with("--") && eq != std::string_view::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const Spec* spec = find_spec(name);
    if (spec == nullptr) {
      std::string m = "unknown option '";
      m += args[i];
      m += "'";
      return fail(m);
    }
    if (!spec->repeatable && !seen.insert(spec->name).second) {
      std::string m(spec->name);
      m += " given twice";
      return fail(m);
    }
    if (spec->takes_value && !value) {
      if (i + 1 >= args.size()) {
        std::string m(spec->name);
        m += " needs a value";
        return fail(m);
      }
      value = args[++i];
    } else if (!spec->takes_value && value) {
      std::string m(spec->name);
      m += " takes no value";
      return fail(m);
    }
    const std::string_view v = value.value_or("");
    const std::string_view n = spec->name;
    if (n == "--help") {
      o.help = true;
    } else if (n == "--quiet") {
      o.quiet = true;
    } else if (n == "--no-limit-fault") {
      o.robot.faults.fault_on_limit = false;
    } else if (n == "--iface") {
      if (v.empty()) return fail(bad(n, v, "an interface name such as vcan0"));
      o.iface = v;
    } else if (n == "--log") {
      o.log_path = v;
    } else if (n == "--ready-file") {
      o.ready_file = v;
    } else if (n == "--start-deg") {
      const auto parts = split(v, ',');
      if (parts.size() != static_cast<std::size_t>(kNodes)) return fail(bad(n, v, "six angles in degrees, a1,..,a6"));
      for (int j = 0; j < kNodes; ++j) {
        const auto a = number(parts[static_cast<std::size_t>(j)]);
        if (!a) return fail(bad(n, v, "six angles in degrees, a1,..,a6"));
        o.robot.q_start_rad(j) = core::deg2rad(*a);
      }
    } else if (n == "--delay") {
      const auto d = number(v);
      if (!d || *d < 0.0) return fail(bad(n, v, "a delay in seconds >= 0"));
      o.robot.delay_s = *d;
    } else if (n == "--node-base") {
      const auto b = whole(v);
      if (!b || *b < 1 || *b + kNodes - 1 > 126) return fail(bad(n, v, "a node-ID 1..121 (nodes base..base+5 <= 126)"));
      o.robot.node_base = static_cast<std::uint8_t>(*b);
    } else if (n == "--velocity-margin") {
      const auto m = number(v);
      if (!m || *m < 0.0 || *m > 1.0) return fail(bad(n, v, "a fraction in [0, 1]"));
      o.robot.velocity_margin = *m;
    } else if (n == "--drop-tpdo") {
      const auto f = number(v);
      if (!f || *f < 0.0 || *f > 1.0) return fail(bad(n, v, "a fraction in [0, 1]"));
      o.robot.faults.drop_tpdo_fraction = *f;
    } else if (n == "--seed") {
      const auto s = whole(v);
      if (!s) return fail(bad(n, v, "a non-negative integer"));
      o.robot.faults.seed = *s;
    } else if (n == "--delay-tpdo-ms") {
      const std::size_t at = v.find('@');
      const auto ms = number(v.substr(0, at));
      const auto from = at == std::string_view::npos ? std::optional<double>(0.0) : number(v.substr(at + 1));
      if (!ms || *ms < 0.0 || *ms > 1000.0 || !from || *from < 0.0) {
        return fail(bad(n, v, "MS[@T]: milliseconds in 0..1000, from T >= 0 s after the first SYNC"));
      }
      o.robot.faults.delay_tpdo_ns = std::llround(*ms * 1e6);
      o.robot.faults.delay_tpdo_at_s = *from;
    } else if (n == "--no-heartbeat") {
      NodeAt r{};
      if (!node_at(v, false, r)) return fail(bad(n, v, "NODE@T (node-ID, seconds >= 0 after the first SYNC)"));
      no_heartbeat.push_back(r);
    } else if (n == "--stop-tpdo") {
      NodeAt r{};
      if (!node_at(v, false, r)) return fail(bad(n, v, "NODE@T (node-ID, seconds >= 0 after the first SYNC)"));
      stop_tpdo.push_back(r);
    } else if (n == "--silent-node" || n == "--fault-statusword") {
      NodeAt r{};
      const char* when = n == "--silent-node" ? "NODE@T (node-ID, seconds >= 0 after power-on)"
                                              : "NODE@T (node-ID, seconds >= 0 after the first SYNC)";
      if (!node_at(v, false, r)) return fail(bad(n, v, when));
      (n == "--silent-node" ? silent_node : fault_statusword).push_back(r);
    } else if (n == "--lag-joint") {
      const auto lag = joint_lag(v);
      if (!lag) {
        return fail(bad(n, v, "J@T[:TAU] (joint 1..6, seconds >= 0 after the first SYNC, time constant in s >= 0)"));
      }
      const auto js = static_cast<std::size_t>(lag->joint);
      if (o.robot.faults.lag_at_s[js] >= 0.0) {
        return fail("--lag-joint: joint " + std::to_string(lag->joint + 1) + " given twice; give each joint once");
      }
      o.robot.faults.lag_at_s[js] = lag->t_s;
      o.robot.faults.lag_time_constant_s[js] = lag->tau_s;
    } else if (n == "--duplicate-tpdo" || n == "--reorder-tpdo") {
      const auto f = number(v);
      if (!f || *f < 0.0 || *f > 1.0) return fail(bad(n, v, "a fraction in [0, 1]"));
      (n == "--duplicate-tpdo" ? o.robot.faults.duplicate_tpdo_fraction : o.robot.faults.reorder_tpdo_fraction) = *f;
    } else if (n == "--max-drop-burst") {
      const auto b = whole(v);
      if (!b || *b < 1 || *b > std::numeric_limits<std::uint32_t>::max()) {
        return fail(bad(n, v, "a number of TPDO1 >= 1 (the most dropped in a row per node)"));
      }
      o.robot.faults.max_drop_burst = static_cast<std::uint32_t>(*b);
    } else if (n == "--emcy") {
      NodeAt r{};
      if (!node_at(v, true, r)) {
        return fail(bad(n, v, "NODE@T[:CODE] (node-ID, seconds >= 0, hex code 1..FFFF)"));
      }
      if (emcy.size() == kMaxEmcyInjections) return fail("--emcy: at most 8 injections");
      emcy.push_back(r);
    } else if (n == "--silent-at") {
      const auto t = number(v);
      if (!t || *t < 0.0) return fail(bad(n, v, "seconds >= 0 after the first SYNC"));
      silent_at = *t;
    } else if (n == "--no-boot") {
      const auto node = whole(v);
      if (!node) return fail(bad(n, v, "a node-ID"));
      no_boot.push_back(*node);
    } else if (n == "--sdo-abort") {
      const auto parts = split(v, ':');
      const auto node = parts.empty() ? std::nullopt : whole(parts[0]);
      const auto index = parts.size() >= 2 ? hex(parts[1]) : std::nullopt;
      const auto code = parts.size() == 3 ? hex(parts[2]) : std::optional<std::uint64_t>(hal::canopen::kSdoAbortNoObject);
      if (parts.size() < 2 || parts.size() > 3 || !node || !index || *index > 0xFFFF || !code || *code == 0 ||
          *code > 0xFFFFFFFFULL) {
        return fail(bad(n, v, "NODE:INDEX[:CODE] (node-ID, hex index, hex abort code)"));
      }
      if (sdo_abort.size() == kMaxSdoAbortInjections) return fail("--sdo-abort: at most 8 injections");
      sdo_abort.push_back({*node, static_cast<std::uint16_t>(*index), static_cast<std::uint32_t>(*code)});
    } else if (n == "--units") {
      const auto parts = split(v, ':');
      NodeUnits u{};
      const auto node = parts.empty() ? std::nullopt : whole(parts[0]);
      // A plain double, 0 when missing or bad (refused below like any value <= 0): gcc 12 took
      // a std::optional<double> here for maybe-uninitialized once parse_cli grew (a false positive).
      const double cpr = parts.size() >= 2 ? number(parts[1]).value_or(0.0) : 0.0;
      const auto sign = parts.size() >= 3 ? signed_whole(parts[2]) : std::optional<std::int64_t>(1);
      const auto offset = parts.size() >= 4 ? signed_whole(parts[3]) : std::optional<std::int64_t>(0);
      if (parts.size() < 2 || parts.size() > 4 || !node || !(cpr > 0.0) || !sign ||
          (*sign != 1 && *sign != -1) || !offset) {
        return fail(bad(n, v, "NODE:COUNTS_PER_RAD[:SIGN[:OFFSET]] (counts/rad > 0, sign 1 or -1)"));
      }
      u.node = *node;
      u.units.counts_per_rad = cpr;
      u.units.sign = static_cast<int>(*sign);
      u.units.zero_offset_counts = *offset;
      units.push_back(u);
    } else if (n == "--priority") {
      const auto p = whole(v);
      if (!p || *p < 1 || *p > 99) return fail(bad(n, v, "a SCHED_FIFO priority 1..99"));
      o.priority = static_cast<int>(*p);
    } else if (n == "--sync-watchdog-periods") {
      const auto p = whole(v);
      if (!p || *p < 1 || *p > 1000) return fail(bad(n, v, "a number of periods 1..1000"));
      o.robot.sync_watchdog_periods = static_cast<int>(*p);
    } else if (n == "--exit-after-idle") {
      const auto s = number(v);
      if (!s || *s <= 0.0) return fail(bad(n, v, "seconds > 0"));
      o.exit_after_idle_s = *s;
    }
  }
  if (o.help) {
    out.ok = true;
    return out;
  }
  if (o.iface.empty()) return fail("--iface IFACE is required (e.g. --iface vcan0)");
  if (seen.contains("--max-drop-burst") && !seen.contains("--drop-tpdo")) {
    return fail("--max-drop-burst limits the drops of --drop-tpdo FRACTION, which is not given");
  }

  // Node-IDs -> joints, now that the base is known.
  const std::uint64_t base = o.robot.node_base;
  const auto joint = [base](std::string_view option, std::uint64_t node, int& j, std::string& err) {
    if (node < base || node >= base + kNodes) {
      err = std::string(option);
      err += ": node ";
      err += std::to_string(node);
      err += " is not one of the drives (nodes ";
      err += std::to_string(base);
      err += "..";
      err += std::to_string(base + kNodes - 1);
      err += ")";
      return false;
    }
    j = static_cast<int>(node - base);
    return true;
  };
  std::string err;
  FaultInjection& f = o.robot.faults;
  for (const NodeAt& r : no_heartbeat) {
    int j = 0;
    if (!joint("--no-heartbeat", r.node, j, err)) return fail(err);
    f.no_heartbeat_at_s[static_cast<std::size_t>(j)] = r.t_s;
  }
  for (const NodeAt& r : stop_tpdo) {
    int j = 0;
    if (!joint("--stop-tpdo", r.node, j, err)) return fail(err);
    double& at = f.stop_tpdo_at_s[static_cast<std::size_t>(j)];
    if (at >= 0.0) {
      std::string m = "--stop-tpdo: node ";
      m += std::to_string(r.node);
      m += " given twice; give each node once";
      return fail(m);
    }
    at = r.t_s;
  }
  for (const auto& [option, list, times] :
       {std::tuple{"--silent-node", &silent_node, &f.silent_node_at_s},
        std::tuple{"--fault-statusword", &fault_statusword, &f.fault_statusword_at_s}}) {
    for (const NodeAt& r : *list) {
      int j = 0;
      if (!joint(option, r.node, j, err)) return fail(err);
      double& at = (*times)[static_cast<std::size_t>(j)];
      if (at >= 0.0) return fail(std::string(option) + ": node " + std::to_string(r.node) + " given twice");
      at = r.t_s;
    }
  }
  for (const NodeAt& r : emcy) {
    int j = 0;
    if (!joint("--emcy", r.node, j, err)) return fail(err);
    f.emcy[f.n_emcy++] = EmcyInjection{j, r.t_s, r.code};
  }
  for (const std::uint64_t node : no_boot) {
    int j = 0;
    if (!joint("--no-boot", node, j, err)) return fail(err);
    f.never_boot = static_cast<core::JointMask>(f.never_boot | (1U << j));
  }
  for (const NodeIndex& r : sdo_abort) {
    int j = 0;
    if (!joint("--sdo-abort", r.node, j, err)) return fail(err);
    f.sdo_abort[f.n_sdo_abort++] = SdoAbortInjection{j, r.index, r.code};
  }
  for (const NodeUnits& u : units) {
    int j = 0;
    if (!joint("--units", u.node, j, err)) return fail(err);
    o.robot.units[static_cast<std::size_t>(j)] = u.units;
  }
  if (silent_at) f.silent_at_s = *silent_at;

  char why[256];
  if (!validate(o.robot, why, sizeof why)) return fail(why);
  out.ok = true;
  return out;
}

}  // namespace cms::host_sim
