// Private to io/nodes: what the plant node knows of the runs it may serve (OwnRuns): the runs
// of its own scenario, or one plant for any run, and the description it answers each run with.
#pragma once

#include <optional>
#include <ostream>
#include <vector>

#include "ehlc/io/dds/transport.h"
#include "ehlc/io/experiments/control_plan.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/nodes/plant_node.h"

namespace ehlc::io::plant_node {

// What the plant node knows of the runs it may serve: its own scenario's plan, or one plant.
class OwnRuns {
 public:
  OwnRuns(const PlantNodeOptions& o, std::ostream& out);

  struct Plant {
    dds::RunInfo own;
    plant::ActuatorParams params;
    plant::ActuatorDrift drift;
    plant::SensorNoise noise;
  };

  // Every plant this node may run: its scenario's runs', or its one plant.
  [[nodiscard]] std::vector<plant::ActuatorParams> plants() const;

  // Our description of the run the controller describes, and the plant to run it with.
  [[nodiscard]] Plant plant_for(const dds::RunInfo& ctrl) const;

 private:
  const PlantNodeOptions& o_;
  std::optional<ScenarioDocument> doc_;
  ScenarioMeta meta_;
  std::optional<detail::ControlPlan> plan_;
  PlantConfig rig_;
};

}  // namespace ehlc::io::plant_node
