// The experiments' remote plant (experiments/remote_plant.h) over DDS: `ehlc run --dds`, each
// run described as both nodes compute it from the scenario, and run by the controller node.
#pragma once

#include "ehlc/io/dds/transport.h"
#include "ehlc/io/experiments/control_plan.h"
#include "ehlc/io/experiments/remote_plant.h"
#include "ehlc/io/nodes/controller_node.h"

namespace ehlc::io::dds {

/// The run description of `run` (transport.h) as both nodes compute it from the scenario.
RunInfo describe_for_dds(const detail::ControlPlan& plan, const detail::ControlRun& run, const detail::RunIdentity& id);

/// What a run over DDS adds to its metrics: the link's counts and the controller's own latency.
nlohmann::json link_json(const LinkReport& r);

class DdsRemotePlant final : public RemotePlant {
 public:
  explicit DdsRemotePlant(Controller& controller) noexcept : controller_(controller) {}

  void await_enable(const std::string& run, std::ostream& out) override { controller_.await_enable(run, out); }
  CompensationResult run(const detail::ControlPlan& plan, const detail::ControlRun& run, const detail::RunIdentity& id,
                         const control::CompensationLaw& law, const fuzzy::RuleBase& model,
                         rt::SetpointSource& setpoints, const rt::RecordSink<control::CompensationSample>& sink,
                         const rt::SnapshotSink<fuzzy::RuleBase>& snapshots, std::ostream& out) override;
  nlohmann::json report_link(std::ostream& out) const override;

 private:
  Controller& controller_;
};

}  // namespace ehlc::io::dds
