// Rendering of the real-time figures. JSON is written by hand like the common
// part of the summary (fixed key order, %.17g numbers), so both read alike.
#include "rt/rt_summary.hpp"

#include "exit_codes.hpp"
#include "number_text.hpp"
#include "rt/stop_signal.hpp"
#include "text_cat.hpp"

#include "cms/core/robot_model.hpp"
#include "cms/hal/drive.hpp"

#include <cmath>
#include <cstdio>

namespace cms::app {
namespace {

std::string jstr(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(u));
      out += buf;
    } else {
      out += c;
    }
  }
  return cat(out, "\"");
}

std::string jnum(double x) { return std::isfinite(x) ? format_double(x) : std::string("null"); }
std::string jcount(std::uint64_t n) { return std::to_string(n); }
const char* jbool(bool b) { return b ? "true" : "false"; }

std::string stats_json(const ComputeStats& s) {
  return cat("{\"median\": ", jnum(s.median_us), ", \"p99\": ", jnum(s.p99_us), ", \"max\": ", jnum(s.max_us), "}");
}

const char* stream_state_name(StreamState s) {
  switch (s) {
    case StreamState::Waiting: return "waiting";
    case StreamState::Streaming: return "streaming";
    case StreamState::Holding: return "holding";
    case StreamState::TimedOut: return "timed_out";
    case StreamState::StartTimedOut: return "start_timed_out";
  }
  return "unknown";
}

}  // namespace

std::string exit_reason_text(const LoopOutcome& o, int max_consecutive_overruns) {
  std::string s;
  switch (o.reason) {
    case ExitReason::Signal:
      s = cat("signal ", signal_name(o.signal));
      break;
    case ExitReason::Overruns:
      s = cat("overruns (", std::to_string(max_consecutive_overruns), " consecutive missed deadlines)");
      break;
    case ExitReason::DriveFault:
      s = cat("drive_fault: ", hal::to_string(o.fault.code), ": ", o.fault.reason.data());
      break;
    case ExitReason::NoStartPosition:
      s = "no_start_position: the drive's first measurement did not cover every joint";
      break;
    case ExitReason::FollowingError:
      {
        char window[96];
        std::snprintf(window, sizeof window, "%.3g deg for %.3g s", core::rad2deg(o.following_error_window_rad),
                      o.following_error_time_s);
        s = cat("following_error: joint A", std::to_string(o.following_error_joint),
                " did not follow its targets (|measured - the predictor's replay| > ", window, "); braked to rest");
      }
      break;
    default:
      s = to_string(o.reason);
      break;
  }
  if (o.braked) s += "; the IK's stop did not settle, joints braked at qdd_max";
  if (o.stop_timed_out) s += "; safe stop timed out before reaching rest (drive disabled anyway)";
  return s;
}

int exit_code_for(const LoopOutcome& o) {
  switch (o.reason) {
    case ExitReason::Completed:
    case ExitReason::Signal:
      return o.stop_timed_out ? kExitRunFailed : kExitOk;
    case ExitReason::Overruns: return kExitOverruns;
    case ExitReason::StreamTimeout: return kExitStreamTimeout;
    case ExitReason::StartTimeout: return kExitStartTimeout;
    case ExitReason::DriveFault:
      return o.fault.code == hal::DriveFault::StartupFailed ? kExitDriveStartup : kExitDriveFault;
    case ExitReason::NoStartPosition:
    case ExitReason::FollowingError: return kExitDriveFault;
  }
  return kExitRunFailed;
}

std::vector<std::pair<std::string, std::string>> rt_summary_fields(const RtReport& r) {
  const LoopOutcome& o = r.loop;
  const LoopCounters& c = o.counters;
  const hal::DriveStats& ds = o.drive_stats;
  std::vector<std::pair<std::string, std::string>> f;
  f.emplace_back("wake_latency_us", stats_json(r.wake_latency_us));
  f.emplace_back("overruns", jcount(c.overruns));
  f.emplace_back("loop", cat("{\"cycles_executed\": ", jcount(c.cycles), ", \"skipped_periods\": ", jcount(c.skipped_periods),
                             ", \"max_consecutive_overruns\": ", jcount(c.max_consecutive_overruns),
                             ", \"overrun_limit\": ", std::to_string(r.max_consecutive_overruns),
                             ", \"log_records_dropped\": ", jcount(c.dropped_records),
                             ", \"log_records_written\": ", jcount(r.records_logged),
                             ", \"meas_invalid_cycles\": ", jcount(c.meas_invalid_cycles), "}"));
  f.emplace_back("moves", cat("{\"approach_s\": ", jnum(o.approach_s), ", \"approach_done\": ", jbool(o.approach_done),
                              ", \"park_s\": ", jnum(o.park_s), ", \"park_done\": ", jbool(o.park_done), "}"));
  f.emplace_back("safe_stop", cat("{\"cycles\": ", jcount(c.stop_cycles), ", \"brake_cycles\": ", jcount(c.brake_cycles),
                                  ", \"at_rest\": ", jbool(o.stopped_at_rest),
                                  ", \"timed_out\": ", jbool(o.stop_timed_out), "}"));
  const std::string kind = r.can ? cat("\"kind\": \"can\", \"iface\": ", jstr(r.can->iface))
                                 : cat("\"kind\": \"sim\", \"delay_s\": ", jnum(r.drive_delay_s), ", \"quantum_rad\": ",
                                       jnum(r.drive_quantum_rad));
  f.emplace_back("drive", cat("{", kind, ", \"disabled\": ", jbool(o.drive_disabled),
                              ", \"reads\": ", jcount(ds.reads), ", \"writes\": ", jcount(ds.writes),
                              ", \"missing_measurements\": ", jcount(ds.missing_measurements),
                              ", \"would_block\": ", jcount(ds.would_block),
                              ", \"protection_faults\": ", jcount(ds.protection_faults),
                              ", \"errors\": ", jcount(ds.errors), ", \"fault\": ", jstr(hal::to_string(o.fault.code)),
                              ", \"fault_joint\": ", std::to_string(o.fault.joint),
                              ", \"fault_reason\": ", jstr(o.fault.reason.data()),
                              ", \"predicted_measurements\": ", jcount(ds.predicted_measurements), "}"));
  if (r.can) {
    const hal::canopen::CanMasterStats& m = r.can->master;
    const hal::CanBusStats& b = r.can->bus;
    std::string missing = "[";
    for (std::size_t i = 0; i < m.tpdo_missing.size(); ++i) missing += cat(i > 0 ? ", " : "", jcount(m.tpdo_missing[i]));
    f.emplace_back("can", cat("{\"iface\": ", jstr(r.can->iface), ", \"fault_node\": ", std::to_string(r.can->fault_node),
                              ", \"syncs_sent\": ", jcount(m.syncs_sent), ", \"rpdos_sent\": ", jcount(m.rpdos_sent),
                              ", \"tpdos_received\": ", jcount(m.tpdos_received), ", \"tpdos_late\": ", jcount(m.tpdos_late),
                              ", \"tpdo_missing\": ", missing, "]",
                              ", \"heartbeats_sent\": ", jcount(m.heartbeats_sent),
                              ", \"heartbeats_received\": ", jcount(m.heartbeats_received),
                              ", \"emcy_received\": ", jcount(m.emcy_received),
                              ", \"unexpected_frames\": ", jcount(m.unexpected_frames),
                              ", \"tx_retries\": ", jcount(m.tx_retries),
                              ", \"bus\": {\"frames_sent\": ", jcount(b.frames_sent),
                              ", \"frames_received\": ", jcount(b.frames_received),
                              ", \"tx_would_block\": ", jcount(b.tx_would_block), ", \"tx_errors\": ", jcount(b.tx_errors),
                              ", \"rx_dropped\": ", jcount(b.rx_dropped), ", \"error_frames\": ", jcount(b.error_frames),
                              ", \"bus_off_events\": ", jcount(b.bus_off_events),
                              ", \"controller_problems\": ", jcount(b.controller_problems),
                              ", \"tx_timeouts\": ", jcount(b.tx_timeouts), "}}"));
  }
  std::string counters = "{";
  for (std::size_t i = 0; i < r.reference_counters.count; ++i) {
    counters += cat(i > 0 ? ", " : "", jstr(r.reference_counters.names[i]), ": ",
                    jcount(r.reference_counters.values[i]));
  }
  f.emplace_back("reference_input", cat("{\"kind\": ", jstr(r.reference_kind), ", \"final_state\": ",
                                        jstr(stream_state_name(o.final_stream_state)), ", \"counters\": ", counters,
                                        "}}"));
  std::string rt = cat("{\"requested\": ", jbool(r.realtime_requested), ", \"required\": ", jbool(r.realtime_required),
                       ", \"steps\": [");
  for (std::size_t i = 0; i < r.realtime.steps.size(); ++i) {
    const RealtimeStep& s = r.realtime.steps[i];
    rt += cat(i > 0 ? ", " : "", "{\"step\": ", jstr(s.name), ", \"ok\": ", jbool(s.ok),
              s.ok ? std::string() : cat(", \"error\": ", jstr(s.error)), "}");
  }
  f.emplace_back("realtime", cat(rt, "]}"));
  return f;
}

void print_rt_summary(const RtReport& r, std::FILE* out) {
  const LoopOutcome& o = r.loop;
  const LoopCounters& c = o.counters;
  std::fprintf(out, "  wake-up latency: median %.1f us, p99 %.1f us, max %.1f us\n", r.wake_latency_us.median_us,
               r.wake_latency_us.p99_us, r.wake_latency_us.max_us);
  std::fprintf(out, "  overruns: %llu (%llu periods skipped, at most %llu in a row, limit %d)%s\n",
               static_cast<unsigned long long>(c.overruns), static_cast<unsigned long long>(c.skipped_periods),
               static_cast<unsigned long long>(c.max_consecutive_overruns), r.max_consecutive_overruns,
               c.dropped_records > 0 ? "" : "; no log records dropped");
  if (c.dropped_records > 0) {
    std::fprintf(out, "  log records dropped (ring full): %llu\n", static_cast<unsigned long long>(c.dropped_records));
  }
  if (o.approach_s > 0.0 || o.park_s > 0.0) {
    std::fprintf(out, "  moves: approach/move %.3f s profile%s, park %.3f s profile%s\n", o.approach_s,
                 o.approach_done ? " (done)" : (o.approach_s > 0.0 ? " (cut short)" : ""), o.park_s,
                 o.park_done ? " (done)" : (o.park_s > 0.0 ? " (cut short)" : ""));
  }
  std::fprintf(out, "  safe stop: %llu cycles (%llu of them joint brake), %s; drive %s\n",
               static_cast<unsigned long long>(c.stop_cycles), static_cast<unsigned long long>(c.brake_cycles),
               o.stopped_at_rest ? "at rest" : (o.stop_timed_out ? "timed out" : "not reached"),
               o.drive_disabled ? "disabled" : "still enabled");
  const hal::DriveStats& ds = o.drive_stats;
  if (r.can) {
    const hal::canopen::CanMasterStats& m = r.can->master;
    const hal::CanBusStats& b = r.can->bus;
    std::uint64_t missing = 0;
    for (const std::uint64_t v : m.tpdo_missing) missing += v;
    std::fprintf(out,
                 "  CAN %s: %llu SYNC, %llu RPDO1, %llu TPDO1 (%llu missing, %llu late), %llu EMCY; bus %llu frames "
                 "sent, %llu received, %llu TX full, %llu dropped on receive, %llu error frames (%llu bus-off)\n",
                 r.can->iface.c_str(), static_cast<unsigned long long>(m.syncs_sent),
                 static_cast<unsigned long long>(m.rpdos_sent), static_cast<unsigned long long>(m.tpdos_received),
                 static_cast<unsigned long long>(missing), static_cast<unsigned long long>(m.tpdos_late),
                 static_cast<unsigned long long>(m.emcy_received), static_cast<unsigned long long>(b.frames_sent),
                 static_cast<unsigned long long>(b.frames_received), static_cast<unsigned long long>(b.tx_would_block),
                 static_cast<unsigned long long>(b.rx_dropped), static_cast<unsigned long long>(b.error_frames),
                 static_cast<unsigned long long>(b.bus_off_events));
  }
  std::fprintf(out, "  %s drive%s: %llu writes, %llu protection faults, %llu errors%s%s\n", r.can ? "CAN" : "sim",
               r.can ? "" : cat(" (delay ", jnum(r.drive_delay_s), " s)").c_str(), static_cast<unsigned long long>(ds.writes),
               static_cast<unsigned long long>(ds.protection_faults), static_cast<unsigned long long>(ds.errors),
               o.fault.code == hal::DriveFault::None ? "" : "; fault: ",
               o.fault.code == hal::DriveFault::None ? "" : o.fault.reason.data());
  if (r.realtime_requested) {
    std::fprintf(out, "  realtime:");
    for (const RealtimeStep& s : r.realtime.steps) std::fprintf(out, " %s %s;", s.name.c_str(), s.ok ? "ok" : "FAILED");
    std::fprintf(out, "\n");
  } else {
    std::fprintf(out, "  realtime: not requested (normal scheduling, memory not locked)\n");
  }
}

}  // namespace cms::app
