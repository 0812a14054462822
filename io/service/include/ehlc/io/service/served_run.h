// The run a service serves (service.h): one run of a control scenario, its starting model
// trained as `ehlc run` trains it.
#pragma once

#include <ostream>
#include <string>

#include "ehlc/io/dds/transport.h"
#include "ehlc/io/experiments/experiment.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/service/service.h"

namespace ehlc::io::service {

/// The served run and its plant.
struct ServedScenario {
  ServedRun run;
  PlantConfig plant;
  double start_m = 0.0;      ///< where the run's reference starts
  dds::RunInfo description;  ///< the run as both nodes describe it (its segments: ticks and index changed)
};

/// The run `run_name` of `doc` (the scenario's only run when empty), which must compensate,
/// read with `o`'s time scale and real-time settings as `ehlc run` reads it; the training stage
/// run for it (described on `out`). Throws ConfigError naming what is wrong.
ServedScenario served_scenario(const ScenarioDocument& doc, const std::string& run_name, const ExperimentOptions& o,
                               std::ostream& out);

}  // namespace ehlc::io::service
