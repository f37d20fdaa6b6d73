// cms-host-sim's exit summary, built from the robot's and the bus's counters.
#include "cms/host_sim/summary.hpp"

#include <cstdio>

namespace cms::host_sim {
namespace {

std::string num(std::uint64_t v) { return std::to_string(v); }

std::string seconds(std::int64_t ns) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f s", static_cast<double>(ns) * 1e-9);
  return b;
}

}  // namespace

std::string summary_text(const SimRobot& robot, const hal::CanBusStats& bus) {
  const SimRobotStats& s = robot.stats();
  std::string t = "cms-host-sim summary: ";
  t += num(s.syncs);
  t += " SYNCs";
  if (robot.seen_sync()) {
    t += " (first ";
    t += seconds(robot.first_sync_ns() - robot.power_on_ns());
    t += " after power-on, last ";
    t += seconds(robot.last_sync_ns() - robot.power_on_ns());
    t += ")";
  }
  t += ", ";
  t += num(s.rpdos);
  t += " RPDO1 received (";
  t += num(s.rpdos_ignored);
  t += " ignored outside operational), ";
  t += num(s.tpdos_sent);
  t += " TPDO1 sent, ";
  t += num(s.tpdos_dropped);
  t += " dropped";
  if (s.tpdos_sent + s.tpdos_dropped > 0) {
    // The fraction really applied: --max-drop-burst makes it less than --drop-tpdo's.
    char pct[48];
    std::snprintf(pct, sizeof pct, " (%.2f %%)",
                  100.0 * static_cast<double>(s.tpdos_dropped) / static_cast<double>(s.tpdos_sent + s.tpdos_dropped));
    t += pct;
  }
  t += ", ";
  t += num(s.drops_skipped);
  t += " drops skipped by --max-drop-burst, ";
  t += num(s.tpdos_stopped);
  t += " withheld by --stop-tpdo, ";
  t += num(s.tpdos_delayed);
  t += " delayed, ";
  t += num(s.tpdos_duplicated);
  t += " duplicated, ";
  t += num(s.tpdos_held_back);
  t += " held back past the next SYNC and ";
  t += num(s.syncs_reversed);
  t += " SYNCs in reverse node order by --reorder-tpdo; ";
  t += num(s.boot_ups);
  t += " boot-ups, ";
  t += num(s.heartbeats_sent);
  t += " heartbeats, ";
  t += num(s.controller_heartbeats);
  t += " controller heartbeats, ";
  t += num(s.nmt_commands);
  t += " NMT commands, ";
  t += num(s.sdo_requests);
  t += " SDO requests (";
  t += num(s.sdo_aborts);
  t += " aborted), ";
  t += num(s.emcys_sent);
  t += " EMCYs sent; ";
  t += num(s.faults);
  t += " faults raised (";
  t += num(s.protection_faults);
  t += " by protection), ";
  t += num(s.limit_violations);
  t += " limit violations, ";
  t += num(s.watchdog_trips);
  t += " SYNC watchdog trips";
  for (int j = 0; j < kNodes; ++j) {
    const NodeView v = robot.node(j);
    if (v.fault_text[0] == '\0') continue;
    t += "; node ";
    t += num(v.node_id);
    t += ": ";
    t += v.fault_text;
  }
  t += "; ";
  t += num(s.malformed_frames);
  t += " malformed and ";
  t += num(s.foreign_frames);
  t += " foreign frames, ";
  t += num(s.frames_suppressed);
  t += " frames suppressed by --silent-at/--silent-node, ";
  t += num(s.tx_failures);
  t += " send failures; bus: ";
  t += num(bus.frames_sent);
  t += " frames sent, ";
  t += num(bus.frames_received);
  t += " received, ";
  t += num(bus.rx_dropped);
  t += " dropped by the kernel, ";
  t += num(bus.error_frames);
  t += " error frames, ";
  t += num(bus.bus_off_events);
  t += " bus-off.\n";
  return t;
}

}  // namespace cms::host_sim
