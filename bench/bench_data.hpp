// Seeded inputs shared by the benchmarks and the WCET run: KR 500 configurations (nominal,
// near-singular, pushed into the joint limits) and complete IK-cycle inputs built on them.
#pragma once

#include "cms/core/ik_step.hpp"
#include "cms/core/robot_model.hpp"

#include <cstdint>
#include <random>
#include <vector>

namespace cms::bench {

using core::Mat6;
using core::Vec6;

enum class Set : std::uint8_t {
  Nominal,       //!< uniform over the joint ranges, 10 deg away from every limit and singularity
  NearSingular,  //!< elbow stretched and/or wrist straight, at 0 .. 1e-2 rad from the singularity
  Locked,        //!< next to the limits and driven into them: the last-moment stop locks joints
};

const char* set_name(Set s) noexcept;

//! One complete cycle input: what ik_step reads, and the state it starts from.
struct IkCase {
  core::IkInput in;
  core::IkState state;
};

struct Rng {
  explicit Rng(std::uint64_t seed) : eng(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(eng); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(eng); }
  double normal() { return std::normal_distribution<double>(0.0, 1.0)(eng); }
  std::mt19937_64 eng;
};

//! The elbow-stretch angle of A3 (the upper arm and the A3 -> wrist line aligned).
double q3_stretched(const core::RobotModel& m) noexcept;

//! n seeded configurations of the set (the same n and seed give the same list).
std::vector<Vec6> configurations(const core::ControllerConfig& cfg, Set set, int n, std::uint64_t seed);

//! n seeded cycle inputs on configurations(set): a reference near r(q) with a rate, a previous
//! command of up to half the speed limit. For Set::Locked, only cases in which ik_step locks
//! at least one joint are kept.
std::vector<IkCase> ik_cases(const core::ControllerConfig& cfg, Set set, int n, std::uint64_t seed);

//! Cycle inputs on the given configurations, built as ik_cases builds them (a reference near
//! r(q) with a rate, a previous command of up to half the speed limit), seeded.
std::vector<IkCase> ik_cases_at(const core::ControllerConfig& cfg, const std::vector<Vec6>& qs, std::uint64_t seed);

//! The geometric Jacobian of the head point, [v; omega] in the base frame (what KDL computes):
//! rebuilt from task_kinematics (J_CE's top rows, and E(eta) times its bottom rows).
Mat6 geometric_jacobian(const core::ControllerConfig& cfg, const Vec6& q);

}  // namespace cms::bench
