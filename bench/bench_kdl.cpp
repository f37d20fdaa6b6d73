// BM_Kdl_Wdls / BM_Kdl_Pinv: Orocos KDL's velocity IK (Jacobian + SVD + inverse) on the same
// KR 500 chain and configurations as BM_IkCycle_*; the chain is checked against our kinematics.
#include "bench_kdl.hpp"

#include "bench_data.hpp"

#include "cms/core/kinematics.hpp"

#include <benchmark/benchmark.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include <algorithm>
#include <cmath>
#include <string>

namespace cms::bench {
namespace {

constexpr int kCases = 512;

KDL::Vector vec(const core::Vec3& v) { return KDL::Vector(v.x(), v.y(), v.z()); }

// RobotModel's chain: joint i is an offset in the parent frame, then a rotation about its local
// axis. In KDL a segment is a joint followed by its tip frame, so the offset to joint i+1 is the
// tip of segment i, and the head point (flange offset, then head offset, no rotation) the last tip.
KDL::Chain kr500_chain(const core::RobotModel& m) {
  KDL::Chain chain;
  chain.addSegment(KDL::Segment("base", KDL::Joint(KDL::Joint::None), KDL::Frame(vec(m.joint_origin_m[0]))));
  for (int i = 0; i < core::kJoints; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    const core::Vec3 tip = i + 1 < core::kJoints ? m.joint_origin_m[iu + 1] : core::Vec3(m.flange_offset_m + m.head_offset_m);
    static constexpr const char* kName[core::kJoints] = {"A1", "A2", "A3", "A4", "A5", "A6"};
    const std::string name = kName[iu];
    chain.addSegment(KDL::Segment(name, KDL::Joint(name, KDL::Vector::Zero(), vec(m.joint_axis[iu]), KDL::Joint::RotAxis),
                                  KDL::Frame(vec(tip))));
  }
  return chain;
}

KDL::JntArray jnt(const Vec6& q) {
  KDL::JntArray a(core::kJoints);
  for (int i = 0; i < core::kJoints; ++i) a(static_cast<unsigned>(i)) = q(i);
  return a;
}

// The solvers' input: KDL's joint arrays and the head twist the previous command produces.
struct KdlCase {
  KDL::JntArray q;
  KDL::Twist v;
};

std::vector<KdlCase> kdl_cases(Set set) {
  const core::ControllerConfig cfg = core::paper_default();
  std::vector<KdlCase> out;
  for (const IkCase& c : ik_cases(cfg, set, kCases, set == Set::Nominal ? 11 : 12)) {
    const Vec6 t = geometric_jacobian(cfg, c.in.q_meas_rad) * c.in.u_prev_rad_s;
    out.push_back({jnt(c.in.q_meas_rad), KDL::Twist(KDL::Vector(t(0), t(1), t(2)), KDL::Vector(t(3), t(4), t(5)))});
  }
  return out;
}

template <typename Solver>
void run(benchmark::State& state, Set set, Solver& solver) {
  const std::vector<KdlCase> cases = kdl_cases(set);
  KDL::JntArray qdot(core::kJoints);
  std::size_t i = 0;
  int failures = 0;
  for (auto _ : state) {
    failures += solver.CartToJnt(cases[i].q, cases[i].v, qdot) < 0 ? 1 : 0;
    benchmark::DoNotOptimize(qdot.data.data());
    benchmark::ClobberMemory();
    i = (i + 1 == cases.size()) ? 0 : i + 1;
  }
  state.counters["solver_errors"] = failures;
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_Kdl_Wdls(benchmark::State& state, Set set) {
  const KDL::Chain chain = kr500_chain(core::paper_default().robot);
  KDL::ChainIkSolverVel_wdls solver(chain);  // default eps 1e-5, maxiter 150
  solver.setLambda(0.2);                      // damping, as the paper's lambda_max
  run(state, set, solver);
}

void BM_Kdl_Pinv(benchmark::State& state, Set set) {
  const KDL::Chain chain = kr500_chain(core::paper_default().robot);
  KDL::ChainIkSolverVel_pinv solver(chain);  // default eps 1e-5, maxiter 150
  run(state, set, solver);
}

}  // namespace

KdlCheck kdl_self_check(const core::ControllerConfig& cfg) {
  KdlCheck check;
  const KDL::Chain chain = kr500_chain(cfg.robot);
  KDL::ChainJntToJacSolver jac_solver(chain);
  KDL::ChainFkSolverPos_recursive fk_solver(chain);
  KDL::Jacobian J(core::kJoints);
  for (const Set set : {Set::Nominal, Set::NearSingular, Set::Locked}) {
    for (const Vec6& q : configurations(cfg, set, 256, 21)) {
      // At |cos(pitch)| < cos_pitch_min our J_CE deliberately bounds E^-1, so the geometric
      // Jacobian cannot be recovered from it there (KDL's is still the same chain's).
      if ((core::task_kinematics(cfg.robot, cfg.ik, q).flags & core::kPitchSingular) != 0U) {
        ++check.skipped_pitch_singular;
        continue;
      }
      const KDL::JntArray qk = jnt(q);
      jac_solver.JntToJac(qk, J);
      const Mat6 ours = geometric_jacobian(cfg, q);
      Mat6 theirs;
      for (int r = 0; r < 6; ++r) {
        for (int c = 0; c < 6; ++c) theirs(r, c) = J(static_cast<unsigned>(r), static_cast<unsigned>(c));
      }
      check.max_jacobian_error =
          std::max(check.max_jacobian_error, (theirs - ours).cwiseAbs().maxCoeff() / ours.cwiseAbs().maxCoeff());
      KDL::Frame f;
      fk_solver.JntToCart(qk, f);
      const core::Vec3 p = core::forward_head(cfg.robot, q).p_m;
      check.max_position_error_m =
          std::max(check.max_position_error_m, (core::Vec3(f.p.x(), f.p.y(), f.p.z()) - p).cwiseAbs().maxCoeff());
      ++check.configurations;
    }
  }
  return check;
}

BENCHMARK_CAPTURE(BM_Kdl_Wdls, nominal, Set::Nominal);
BENCHMARK_CAPTURE(BM_Kdl_Wdls, near_singular, Set::NearSingular);
BENCHMARK_CAPTURE(BM_Kdl_Pinv, nominal, Set::Nominal);
BENCHMARK_CAPTURE(BM_Kdl_Pinv, near_singular, Set::NearSingular);

}  // namespace cms::bench
