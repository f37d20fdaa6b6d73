// BM_IkCycle_Sec5Step / _Sec5Controller: the cost of the controller object and its predictor.
// The same Section V run at the robot's 0.04 s delay, once as bare ik_step calls, once as
// IkController::update (predictor replay, filter, following error, stop bookkeeping + ik_step).
#include "cms/core/ik_controller.hpp"
#include "cms/core/kinematics.hpp"

#include <benchmark/benchmark.h>

#include <vector>

namespace cms::bench {
namespace {

constexpr double kRunS = 20.0;
constexpr double kRdotR_m_s = 0.25;  // the Section V reference: r(q0) + t 0.25 m/s along R

struct Sec5Run {
  std::vector<core::ControllerInput> controller_inputs;  //!< what the controller got, cycle by cycle
  std::vector<core::IkInput> step_inputs;                //!< what its ik_step got
};

//! Records the run: the measurement is the targets replayed through the plant's 0.04 s (the
//! delay line SimDrive executes them with), the reference the paper's ramp.
const Sec5Run& sec5_run() {
  static const Sec5Run run = [] {
    Sec5Run r;
    const core::ControllerConfig cfg = core::paper_default();
    const double Ts = cfg.ik.Ts_s;
    const core::DelaySplit plant = core::split_delay(cfg.ik.predictor_delay_s, Ts, core::kMaxPredictorDelayCycles);
    const core::Vec6 q0 = core::paper_q0();
    const core::Vec6 r0 = core::task_value(cfg.robot, q0);
    core::PredictorHistory executed;
    executed.fill(q0);
    core::IkController c(cfg, 1e-3);
    const auto n = static_cast<std::uint64_t>(kRunS / Ts);
    for (std::uint64_t k = 0; k < n; ++k) {
      core::ControllerInput in;
      in.q_meas_rad = executed.delayed(k, plant);
      in.r_d = r0;
      in.r_d(0) += kRdotR_m_s * static_cast<double>(k) * Ts;
      in.rd_dot(0) = kRdotR_m_s;
      in.has_reference = true;
      const core::Vec6 target = c.target();
      const core::ControllerOutput o = c.update(in);
      r.controller_inputs.push_back(in);
      r.step_inputs.push_back(core::IkInput{o.q_hat_rad, o.u_prev_rad_s, in.r_d, in.rd_dot, true, true, target});
      executed.set(k + 1, o.target_rad);
    }
    return r;
  }();
  return run;
}

void BM_IkCycle_Sec5Step(benchmark::State& state) {
  const core::ControllerConfig cfg = core::paper_default();
  const Sec5Run& run = sec5_run();
  for (auto _ : state) {
    core::IkState st;
    for (const core::IkInput& in : run.step_inputs) {
      core::IkOutput out = core::ik_step(cfg, in, st);
      benchmark::DoNotOptimize(out);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<benchmark::IterationCount>(run.step_inputs.size()));
  state.counters["cycles"] = static_cast<double>(run.step_inputs.size());
}

void BM_IkCycle_Sec5Controller(benchmark::State& state) {
  const core::ControllerConfig cfg = core::paper_default();
  const Sec5Run& run = sec5_run();
  for (auto _ : state) {
    core::IkController c(cfg, 1e-3);
    for (const core::ControllerInput& in : run.controller_inputs) {
      core::ControllerOutput out = c.update(in);
      benchmark::DoNotOptimize(out);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<benchmark::IterationCount>(run.controller_inputs.size()));
  state.counters["cycles"] = static_cast<double>(run.controller_inputs.size());
}

}  // namespace

BENCHMARK(BM_IkCycle_Sec5Step);
BENCHMARK(BM_IkCycle_Sec5Controller);

}  // namespace cms::bench
