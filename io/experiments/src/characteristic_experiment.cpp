// kind = "characteristic": the actuator's v x omega characteristic at four loads and after the
// drift (Figs. 29-30), which is what `ehlc plant` measures.
#include <fstream>

#include "ehlc/io/experiments/plant_characterisation.h"
#include "ehlc/io/experiments/scenario_parts.h"

namespace ehlc::io::detail {

json run_characteristic(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& o,
                        std::ostream& out) {
  // The characterisation sets its own loads and always runs the drift (docs/actuator.md).
  const PlantSpec rig = read_plant_spec(root, meta, false, false);
  root.reject_unknown_keys();
  check_characterisation(rig.config, root.source() + ": ");
  if (o.check_only) return json::object();
  characterise_plant(rig.config, {o.out_dir, o.plot_dir / "plant_figures.py", o.plots, o.shown_out_dir}, out);
  std::ifstream in(o.out_dir / "summary.json");
  json j = json::parse(in);
  j["profile"] = "both";  // the plant's own characteristic: no method, the same under either profile
  return j;
}

}  // namespace ehlc::io::detail
