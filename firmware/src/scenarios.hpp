// Built-in reference scenarios for `cms-ik simulate --scenario NAME`: a registry of
// name, description, default duration, start pose and reference generator.
#pragma once

#include "reference_source.hpp"

#include "cms/core/robot_model.hpp"

#include <functional>
#include <span>
#include <string>
#include <string_view>

namespace cms::app {

//! r_d(t) and its rate for a run anchored at r0 = r(q_start): scenarios describe
//! motion relative to where the cabin starts, so --start-deg moves them along.
using ScenarioGenerator = std::function<RefSample(const core::Vec6& r0, double t_s)>;

struct Scenario {
  std::string_view name;
  std::string_view description;  //!< one line, for --list-scenarios
  double default_duration_s;
  core::Vec6 (*start_q)();  //!< default start pose (rad)
  ScenarioGenerator generate;
};

//! All built-ins, in the order --list-scenarios shows them.
std::span<const Scenario> scenarios();
//! nullptr when there is no scenario of that name.
const Scenario* find_scenario(std::string_view name);
//! "paper-sec5, sine-R, ..." for messages.
std::string scenario_names();

//! A scenario bound to its anchor pose, as the simulator samples it.
class ScenarioReference final : public ReferenceSource {
 public:
  ScenarioReference(const Scenario& s, const core::Vec6& r0) : scenario_(&s), r0_(r0) {}
  RefSample sample(double t_s) const override { return scenario_->generate(r0_, t_s); }

 private:
  const Scenario* scenario_;
  core::Vec6 r0_;
};

}  // namespace cms::app
