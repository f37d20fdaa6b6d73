// The simulation loop. The order per cycle is fixed: sample, step, log,
// accumulate, integrate; nothing but ik_step sits between the two clock reads.
#include "simulate.hpp"

#include <chrono>
#include <cmath>

namespace cms::app {

std::uint64_t cycle_count(double duration_s, double Ts_s) noexcept {
  if (!(duration_s > 0.0) || !(Ts_s > 0.0)) return 0;
  // The 1e-9 keeps 1.2 s / 12 ms = 100.00000000000001 from becoming 101 cycles.
  return static_cast<std::uint64_t>(std::ceil(duration_s / Ts_s - 1e-9));
}

RunFigures simulate(const SimulationSetup& setup, RunLogWriter* log) {
  using Clock = std::chrono::steady_clock;
  const core::ControllerConfig& cfg = setup.cfg;
  const double Ts = cfg.ik.Ts_s;
  const std::uint64_t n = cycle_count(setup.duration_s, Ts);
  SummaryAccumulator acc(cfg.robot, Ts, static_cast<std::size_t>(n));

  core::IkState state;
  core::Vec6 q = setup.q_start_rad;
  core::Vec6 u_prev = core::Vec6::Zero();  // the robot is at rest before the start
  for (std::uint64_t k = 0; k < n; ++k) {
    // t_k from k, not by accumulation, so rounding does not drift over a long run.
    const double t = static_cast<double>(k) * Ts;
    const RefSample ref = setup.reference->sample(t);
    const core::IkInput in{q, u_prev, ref.r_d, ref.rd_dot, ref.valid};

    const Clock::time_point t0 = Clock::now();
    const core::IkOutput out = core::ik_step(cfg, in, state);
    const Clock::time_point t1 = Clock::now();

    const core::Vec6 q_next = q + Ts * out.u_rad_s;
    if (log != nullptr) log->write(LogRow{t, q, out.u_rad_s, out.diag});
    acc.add(t, u_prev, out, q_next, std::chrono::duration<double, std::micro>(t1 - t0).count());
    q = q_next;
    u_prev = out.u_rad_s;
  }
  return acc.finish();
}

}  // namespace cms::app
