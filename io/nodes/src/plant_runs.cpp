// The runs the plant node serves (plant_runs.h): which plant each run gets, and the description
// the node answers the controller's with.
#include "plant_runs.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>

#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/nodes/remote_plant.h"

namespace ehlc::io::plant_node {

using dds::RunInfo;

OwnRuns::OwnRuns(const PlantNodeOptions& o, std::ostream& out) : o_(o) {
  if (!o.scenario.empty() || o.embedded_scenario) {
    doc_ = load_scenario(o.embedded_scenario ? std::filesystem::path() : o.scenario);
    const ConfigTable root(doc_->table, doc_->source, "");
    meta_ = read_meta(root, doc_->base_dir);
    if (meta_.kind != ScenarioKind::kControl) {
      throw ConfigError(doc_->source + ": a plant node serves the runs of a control scenario (kind = \"control\")");
    }
    ExperimentOptions eo;
    eo.time_scale = o.time_scale;
    std::ostringstream warnings;  // the controller reports them
    plan_.emplace(detail::read_control_plan(root, meta_, eo, warnings));
    out << "plant     serves the runs of " << doc_->source << "\n";
  } else {
    rig_ = load_plant(o.params);
    out << "plant     " << (o.params.empty() ? "embedded lab-rig" : o.params) << ", any run at " << o.period_us
        << " us from y = " << o.initial_position_m << " m\n";
  }
}

std::vector<plant::ActuatorParams> OwnRuns::plants() const {
  if (!plan_) return {rig_.params};
  std::vector<plant::ActuatorParams> all;
  for (const detail::ControlRun& r : plan_->runs) all.push_back(detail::run_plant(*plan_, r.spec).params);
  return all;
}

OwnRuns::Plant OwnRuns::plant_for(const RunInfo& ctrl) const {
  if (plan_) {
    const auto it = std::find_if(plan_->runs.begin(), plan_->runs.end(),
                                 [&](const detail::ControlRun& r) { return r.spec.name == ctrl.run_name; });
    if (it == plan_->runs.end()) {
      RunInfo none;
      none.role = ehlc_ROLE_PLANT;
      none.run_index = ctrl.run_index;
      none.scenario_name = meta_.name;
      none.run_name = "(no run '" + ctrl.run_name + "' in " + doc_->source + ")";
      none.timing = o_.timing;
      return {none, {}, {}, {}};
    }
    RunInfo own = dds::describe_for_dds(*plan_, *it, {meta_.name, doc_->text, o_.time_scale, ctrl.run_index, 1});
    own.role = ehlc_ROLE_PLANT;
    own.run_count = ctrl.run_count;
    if (o_.service) {  // a service's segment: as long as its controller says, from where the piston is
      own.ticks = ctrl.ticks;
      own.initial_position_m = ctrl.initial_position_m;
    }
    own.scenario_text.clear();
    own.timing = o_.timing;
    const PlantConfig rig = detail::run_plant(*plan_, it->spec);
    return {own, rig.params, rig.drift, rig.noise};
  }
  // One plant for any run: the scenario is the controller's business.
  RunInfo own = ctrl;
  own.role = ehlc_ROLE_PLANT;
  own.scenario_text.clear();
  own.parameter_hash = dds::parameter_hash(rig_.params, rig_.drift, rig_.noise);
  own.seed = 1;
  own.period_ns = std::llround(o_.period_us * 1e3);
  own.substep_s = rig_.params.substep_s;
  own.initial_position_m = o_.initial_position_m;
  own.timing = o_.timing;
  return {own, rig_.params, rig_.drift, rig_.noise};
}

}  // namespace ehlc::io::plant_node
