// The reference sources of `cms-ik run`. Deterministic ones are the offline
// simulator's own (scenarios, CSV), so a real-time run can be compared with it.
#include "rt/reference_factory.hpp"

#include "reference_csv.hpp"
#include "rt/udp_endpoint.hpp"
#include "rt/udp_reference.hpp"
#include "scenarios.hpp"
#include "simulate_command.hpp"
#include "text_cat.hpp"

#include "cms/core/kinematics.hpp"

#include <algorithm>
#include <utility>

namespace cms::app {

Outcome<RunReference> make_run_reference(const RunOptions& o, const AppConfig& cfg) {
  if (o.scenario && o.reference) {
    return fail("--scenario and --reference are mutually exclusive, expected one of them");
  }
  RunReference r;
  if (o.udp) {
    // Bound now, before the loop: a port in use fails the run before anything moves.
    Outcome<StreamSettings> endpoint = parse_udp_endpoint(*o.udp, cfg.stream);
    if (!endpoint) return fail(endpoint.error());
    if (o.udp_key) {
      std::array<char, 256>& k = endpoint.value().key_file;
      k.fill('\0');
      std::copy_n(o.udp_key->begin(), std::min(o.udp_key->size(), k.size() - 1), k.begin());
    }
    Outcome<std::unique_ptr<UdpReference>> opened = UdpReference::open(endpoint.value());
    if (!opened) return fail(opened.error());
    r.q_start_rad = core::paper_q0();
    r.kind = "udp";
    r.cycle = std::move(opened).value();  // no default duration: until the stream stops
    return r;
  }
  if (o.reference) {
    Outcome<CsvTrajectory> loaded = load_reference_csv(*o.reference);
    if (!loaded) return fail(loaded.error());
    auto csv = std::make_unique<CsvTrajectory>(std::move(loaded).value());
    r.default_duration_s = std::max(csv->last_time_s(), 0.0) + kReferenceTail_s;
    r.q_start_rad = core::paper_q0();
    r.kind = "csv";
    r.reference_file = *o.reference;
    r.source = std::move(csv);
  } else {
    const std::string name = o.scenario.value_or(std::string(kDefaultScenario));
    const Scenario* s = find_scenario(name);
    if (s == nullptr) return fail(cat("unknown scenario '", name, "', expected one of: ", scenario_names()));
    r.q_start_rad = s->start_q();
    r.default_duration_s = s->default_duration_s;
    r.kind = "scenario";
    r.scenario = std::string(s->name);
    r.source = std::make_unique<ScenarioReference>(*s, core::task_value(cfg.controller.robot, r.q_start_rad));
  }
  r.cycle = std::make_unique<SampledReference>(*r.source);
  return r;
}

}  // namespace cms::app
