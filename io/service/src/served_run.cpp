// The run a service serves (served_run.h).
#include "ehlc/io/service/served_run.h"

#include <algorithm>

#include "ehlc/io/dds/transport.h"
#include "ehlc/io/experiments/control_plan.h"
#include "ehlc/io/experiments/experiment.h"
#include "ehlc/io/experiments/run_outputs.h"
#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/nodes/remote_plant.h"

namespace ehlc::io::service {

ServedScenario served_scenario(const ScenarioDocument& doc, const std::string& run_name, const ExperimentOptions& o,
                               std::ostream& out) {
  const double time_scale = o.time_scale;
  const ConfigTable root(doc.table, doc.source, "");
  const ScenarioMeta meta = read_meta(root, doc.base_dir);
  if (meta.kind != ScenarioKind::kControl) {
    throw ConfigError(doc.source + ": a service serves a run of a control scenario (kind = \"control\")");
  }
  const detail::ControlPlan plan = detail::read_control_plan(root, meta, o, out);
  std::string names;
  for (const detail::ControlRun& r : plan.runs) names += (names.empty() ? "" : ", ") + r.spec.name;
  const detail::ControlRun* run = nullptr;
  if (run_name.empty()) {
    if (plan.runs.size() != 1)
      throw ConfigError(doc.source + ": a service serves one run; choose it with --run (the runs: " + names + ")");
    run = &plan.runs.front();
  } else {
    const auto it = std::find_if(plan.runs.begin(), plan.runs.end(),
                                 [&](const detail::ControlRun& r) { return r.spec.name == run_name; });
    if (it == plan.runs.end())
      throw ConfigError(doc.source + ": no run named '" + run_name + "' (the runs: " + names + ")");
    run = &*it;
  }
  if (!run->compensates()) {
    throw ConfigError(doc.source + ": run '" + run->spec.name + "' uses no model (a service learns and serves one)");
  }
  detail::Training stage(plan.training, plan.rig.config, time_scale);
  detail::train(plan, stage, out);
  const control::CompensationLaw law(run->law);
  detail::StartingModel start = detail::starting_model(*run, law, stage, meta.seed);
  const PlantConfig plant = detail::run_plant(plan, run->spec);
  ServedScenario s{ServedRun{meta.name + "/" + run->spec.name, run->law, std::move(start.model), run->runtime,
                             dds::parameter_hash(plant.params, plant.drift, plant.noise), run->runtime.schedule.learn},
                   plant, run->spec.reference.at(0.0),
                   dds::describe_for_dds(plan, *run, {meta.name, doc.text, time_scale, 0, 1})};
  return s;
}

}  // namespace ehlc::io::service
