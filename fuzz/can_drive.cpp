// Fuzz target: the CANopen master (CanDrive) against six scripted drives on the in-process
// loopback bus, with a third node injecting arbitrary frames, error reports and drive faults.
#include "fuzz_support.hpp"

#include "support_fake_drives.hpp"

#include "cms/core/robot_model.hpp"
#include "cms/hal/can/loopback_bus.hpp"
#include "cms/hal/canopen/can_drive.hpp"
#include "cms/hal/canopen/protocol.hpp"
#include "cms/hal/sim_drive.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>

using namespace cms;
using namespace cms::hal;
using namespace cms::hal::canopen;
using core::Vec6;

namespace {

const core::ControllerConfig kCfg = core::paper_default();
const double kTs = kCfg.ik.Ts_s;
const std::int64_t kTsNs = std::llround(kTs * 1e9);
constexpr std::uint8_t kBase = 1;
constexpr double kCountsPerRad = 1'000'000.0;  // JointUnits' default, the one used here

//! Frames the noise node sends at a time of its own (during start-up and collection).
struct Noise {
  LoopbackPort* port = nullptr;
  std::array<std::int64_t, 16> due{};
  std::array<CanFrame, 16> frame{};
  std::size_t n = 0;
  static void service(void* self, std::int64_t now) {
    auto* z = static_cast<Noise*>(self);
    for (std::size_t i = 0; i < z->n;) {
      if (z->due[i] <= now) {
        (void)z->port->send(z->frame[i]);
        z->due[i] = z->due[z->n - 1];
        z->frame[i] = z->frame[z->n - 1];
        --z->n;
      } else {
        ++i;
      }
    }
  }
  void add(std::int64_t t, const CanFrame& f) {
    if (n == due.size()) return;
    due[n] = t;
    frame[n] = f;
    ++n;
  }
};

//! A frame a confused or hostile node might send: mostly on the COB-IDs the master
//! consumes (EMCY, TPDO1, SDO response, heartbeat of our nodes), any length and payload.
CanFrame noise_frame(fuzz::Bytes& b) {
  static constexpr std::array<std::uint32_t, 8> kFn = {0x080, 0x180, 0x580, 0x700, 0x000, 0x200, 0x600, 0x280};
  CanFrame f;
  const std::uint8_t sel = b.byte();
  if ((sel & 0xC0U) == 0xC0U) {
    f.id = b.take<std::uint16_t>() & 0x7FFU;
  } else {
    f.id = kFn[sel & 7U] + (kFn[sel & 7U] == 0 ? 0U : static_cast<std::uint32_t>(kBase + ((sel >> 3) & 7U)));
  }
  f.len = static_cast<std::uint8_t>(b.byte() % 9U);
  f.rtr = (sel & 0xC0U) == 0x80U && (sel & 0x20U) != 0U;
  for (auto& d : f.data) d = b.byte();
  return f;
}

struct RpdoWatch {
  std::array<bool, 6> seen{};
  std::array<std::int32_t, 6> last{};
  std::size_t scanned = 0;
};

//! Every RPDO1 the master has put on the wire since the last scan: never a target beyond the
//! limits (except holding a drive exactly where it stands), never a step beyond Ts qd_max.
void scan_rpdos(const LoopbackMedium& m, const SimDriveLimits& L, RpdoWatch& w) {
  const auto& t = m.trace();
  for (; w.scanned < t.size(); ++w.scanned) {
    const LoopbackMedium::Stamped& s = t[w.scanned];
    Pdo1 p;
    if (s.port != 0 || !decode_rpdo1(s.frame, p)) continue;
    CMS_FUZZ_CHECK(p.node >= kBase && p.node < kBase + 6, "the master addresses only its own nodes");
    const std::size_t j = p.node - kBase;
    const int ji = static_cast<int>(j);
    const double q = p.position_counts / kCountsPerRad;
    if (w.seen[j]) {
      const double step = std::fabs(static_cast<double>(p.position_counts) - static_cast<double>(w.last[j]));
      const double max_step = kTs * L.qd_max_rad_s(ji) * kCountsPerRad * (1.0 + 1e-9) + 1.0;  // + 1 count rounding
      CMS_FUZZ_CHECK(step <= max_step, "no RPDO1 target steps beyond Ts qd_max from the previous one");
      if (p.position_counts != w.last[j]) {
        CMS_FUZZ_CHECK(q <= L.q_max_rad(ji) + 1e-6 && q >= L.q_min_rad(ji) - 1e-6,
                       "no RPDO1 moves a target beyond the joint limits");
      }
    }
    w.seen[j] = true;
    w.last[j] = p.position_counts;
  }
}

//! What check_target() must refuse, with a margin that rounding cannot bridge.
bool clearly_breaks_rules(const Vec6& next, const Vec6& last, const SimDriveLimits& L) {
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(next(i))) return true;
    if (next(i) > L.q_max_rad(i) + 1e-6 || next(i) < L.q_min_rad(i) - 1e-6) return true;
    if (std::fabs(next(i) - last(i)) > kTs * L.qd_max_rad_s(i) * (1.0 + 1e-6) + 1e-6) return true;
  }
  return false;
}

bool sync_after(const LoopbackMedium& m, std::size_t from) {
  const auto& t = m.trace();
  for (std::size_t i = from; i < t.size(); ++i) {
    if (t[i].port == 0 && is_sync(t[i].frame)) return true;
  }
  return false;
}

void check_fault(const CanDrive& d) {
  const DriveFaultInfo& f = d.fault();
  CMS_FUZZ_CHECK(f.code != DriveFault::None, "a faulted drive says why (code)");
  CMS_FUZZ_CHECK(f.reason[0] != '\0', "a faulted drive says why (reason)");
  CMS_FUZZ_CHECK(std::memchr(f.reason.data(), '\0', f.reason.size()) != nullptr, "the reason is NUL-terminated");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes b(data, size);
  CanDriveConfig cfg;
  cfg.Ts_s = kTs;
  cfg.node_base = kBase;
  cfg.limits = sim_drive_limits(kCfg.robot);
  const SimDriveLimits& L = cfg.limits;

  test::FakeDriveScript script;
  const core::Vec6 q0 = core::paper_q0();
  for (int i = 0; i < 6; ++i) {
    script.start_counts[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(std::llround(q0(i) * kCountsPerRad));
  }
  const std::uint8_t setup = b.byte();
  if ((setup & 1U) != 0U) {  // drives start anywhere in their range
    for (int i = 0; i < 6; ++i) {
      script.start_counts[static_cast<std::size_t>(i)] =
          static_cast<std::int32_t>(std::llround(b.in_range(L.q_min_rad(i), L.q_max_rad(i)) * kCountsPerRad));
    }
  }
  if ((setup & 2U) != 0U) script.never_boot = b.byte() & 0x3FU;
  if ((setup & 4U) != 0U) script.start_in_fault = b.byte() & 0x3FU;
  if ((setup & 8U) != 0U) script.sticky_fault = b.byte() & 0x3FU;
  if ((setup & 16U) != 0U) {
    script.abort_joint = b.byte() % 6;
    static constexpr std::array<std::uint16_t, 4> kObj = {0x6060, 0x1017, 0x60C2, 0x6064};
    script.abort_index = kObj[b.byte() % 4U];
    script.abort_sub = static_cast<std::uint8_t>(b.byte() % 3U);
    script.abort_code = b.take<std::uint32_t>();
  }

  ManualMonoClock clock;
  LoopbackMedium medium{clock};
  test::FakeDrives fake(medium, 1, kBase, script);
  Noise noise;
  noise.port = &medium.port(2);
  medium.add_service(&Noise::service, &noise);
  CanDrive drive(medium.port(0), clock, cfg);
  RpdoWatch watch;

  // Noise during start-up, at times spread over the first ~65 ms.
  const std::size_t n_boot = (setup & 32U) != 0U ? b.byte() % 8U : 0U;
  for (std::size_t i = 0; i < n_boot; ++i) {
    const std::int64_t t = static_cast<std::int64_t>(b.take<std::uint16_t>()) * 1'000;
    noise.add(t, noise_frame(b));
  }

  const IoResult en = drive.enable();
  scan_rpdos(medium, L, watch);
  if (en != IoResult::Ok) {
    CMS_FUZZ_CHECK(drive.faulted(), "a failed start-up leaves the drive faulted");
    check_fault(drive);
    const std::size_t mark = medium.trace().size();
    drive.disable();
    CMS_FUZZ_CHECK(!sync_after(medium, mark), "no SYNC after a failed start-up");
    scan_rpdos(medium, L, watch);
    return 0;
  }

  const std::int64_t t_start = clock.now_ns() + kTsNs;
  std::uint64_t k = 0;
  Vec6 target = Vec6::Zero();
  bool have_target = false;  // a target was accepted: the master's reference for the step check
  bool was_faulted = false;
  std::size_t fault_mark = 0;
  for (int cycle = 0; cycle < 200 && !b.empty(); ++cycle) {
    const std::uint8_t op = b.byte();
    // Disturbances for this cycle.
    if ((op & 1U) != 0U) {
      const std::size_t n = 1U + b.byte() % 4U;
      for (std::size_t i = 0; i < n; ++i) (void)medium.port(2).send(noise_frame(b));
    }
    if ((op & 2U) != 0U) {  // a frame during the TPDO collection window
      const std::int64_t at = std::max(clock.now_ns(), t_start + static_cast<std::int64_t>(k) * kTsNs) +
                              static_cast<std::int64_t>(b.byte()) * 20'000;
      noise.add(at, noise_frame(b));
    }
    if ((op & 4U) != 0U) medium.port(0).inject_error(b.take<std::uint16_t>() & 0x1FFU);
    if ((op & 8U) != 0U) {
      const std::uint8_t what = b.byte();
      const std::size_t j = (what >> 3) % 6U;
      switch (what & 7U) {
        case 0: fake.drop_tpdos(j, 1 + (b.byte() % 4)); break;
        case 1: fake.delay_tpdos(j, 1 + (b.byte() % 3), static_cast<std::int64_t>(b.byte()) * 100'000); break;
        case 2: fake.send_emcy(j, b.take<std::uint16_t>(), b.byte()); break;
        case 3: fake.raise_fault(j); break;
        case 4: fake.stop_heartbeat(j); break;
        case 5: fake.heartbeat_state(j, (b.byte() & 1U) != 0U ? NmtState::Stopped : NmtState::PreOperational); break;
        default: break;
      }
    }
    // Time moves on: the loop may also run late.
    const std::int64_t due = t_start + static_cast<std::int64_t>(k) * kTsNs +
                             ((op & 0x10U) != 0U ? static_cast<std::int64_t>(b.byte()) * 100'000 : 0);
    if (clock.now_ns() < due) clock.set(due);

    JointMeasurement m;
    const IoResult rr = drive.read(m);
    if (rr == IoResult::Ok || rr == IoResult::WouldBlock) {
      CMS_FUZZ_CHECK(!drive.faulted(), "a faulted drive answers Error");
      CMS_FUZZ_CHECK((m.valid & ~0x3FU) == 0U && (m.predicted & ~m.valid) == 0U, "valid/predicted masks");
      CMS_FUZZ_CHECK(m.cycle == k, "the measurement is of this cycle");
      for (int i = 0; i < 6; ++i) {
        if ((m.valid >> i) & 1U) CMS_FUZZ_CHECK(std::isfinite(m.q_rad(i)), "a valid joint value is finite");
      }
    } else {
      CMS_FUZZ_CHECK(drive.faulted(), "Error from read() means faulted");
    }
    if (!have_target) {
      // The first target is where the drives report they are, as the loop does it; the
      // master compares it with its own start-up view, which the noise may have skewed.
      if (rr != IoResult::Ok || m.valid != 0x3FU) break;
      target = m.q_rad;
    }

    // The target: hold, a step inside the rules, or one that breaks a rule.
    Vec6 next = target;
    const std::uint8_t tw = (op >> 5) & 7U;
    if (tw >= 1 && tw <= 4) {
      for (int i = 0; i < 6; ++i) {
        const double s = kTs * L.qd_max_rad_s(i) * 0.999;
        next(i) = std::clamp(target(i) + b.in_range(-s, s), L.q_min_rad(i), L.q_max_rad(i));
      }
    } else if (tw == 5) {
      const int i = b.byte() % 6;
      static constexpr std::array<double, 4> kBad = {std::numeric_limits<double>::quiet_NaN(),
                                                     std::numeric_limits<double>::infinity(), 1e300, -1e9};
      next(i) = (b.byte() & 1U) != 0U ? kBad[b.byte() % 4U] : target(i) + 2.0 * kTs * L.qd_max_rad_s(i);
    } else if (tw == 6) {
      next(b.byte() % 6) = b.any_double();
    }
    const bool bad = have_target && clearly_breaks_rules(next, target, L);
    const bool faulted_before = drive.faulted();
    const IoResult wr = drive.write(next);
    if (wr == IoResult::Ok) {
      CMS_FUZZ_CHECK(!bad, "a target beyond the rules is refused");
      target = next;
      have_target = true;
      ++k;
    } else {
      CMS_FUZZ_CHECK(drive.faulted(), "a refused target latches a fault");
      if (bad && !faulted_before) {
        const DriveFault c = drive.fault().code;
        CMS_FUZZ_CHECK(c == DriveFault::TargetBeyondLimit || c == DriveFault::TargetTooFast ||
                           c == DriveFault::NonFiniteTarget,
                       "a refused target is reported as a protection fault");
      }
    }
    scan_rpdos(medium, L, watch);
    if (drive.faulted()) {
      check_fault(drive);
      if (!was_faulted) {
        was_faulted = true;
        fault_mark = medium.trace().size();
      }
      CMS_FUZZ_CHECK(!sync_after(medium, fault_mark), "no SYNC once faulted");
    }
    if (!have_target) break;  // the first target was refused
  }
  drive.disable();
  scan_rpdos(medium, L, watch);
  if (was_faulted) CMS_FUZZ_CHECK(!sync_after(medium, fault_mark), "no SYNC once faulted, disable() included");
  return 0;
}
