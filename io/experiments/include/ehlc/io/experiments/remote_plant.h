// A control run's plant in another process (`ehlc run --dds`: the plant node simulates it, or a
// drive answers). The experiments run through this face and know no transport; the nodes room
// implements it over DDS (nodes/remote_plant.h) and the command line hands it in.
#pragma once

#include <nlohmann/json.hpp>

#include <iosfwd>
#include <string>

#include "ehlc/control/compensation.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/io/files/records.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/result.h"

namespace ehlc::io {

namespace detail {
struct ControlPlan;
struct ControlRun;
struct RunIdentity;
}  // namespace detail

class RemotePlant {
 public:
  RemotePlant() = default;
  RemotePlant(const RemotePlant&) = delete;
  RemotePlant& operator=(const RemotePlant&) = delete;
  RemotePlant(RemotePlant&&) = delete;
  RemotePlant& operator=(RemotePlant&&) = delete;
  virtual ~RemotePlant() = default;

  /// Waits until the axis is enabled for `run` (a real plant: each run on its enable).
  virtual void await_enable(const std::string& run, std::ostream& out) = 0;

  /// Runs `run` of `plan` against the plant, each tick's record to `sink`, each snapshot to
  /// `snapshots` when given.
  virtual CompensationResult run(const detail::ControlPlan& plan, const detail::ControlRun& run,
                                 const detail::RunIdentity& id, const control::CompensationLaw& law,
                                 const fuzzy::RuleBase& model, rt::SetpointSource& setpoints,
                                 const rt::RecordSink<control::CompensationSample>& sink,
                                 const rt::SnapshotSink<fuzzy::RuleBase>& snapshots, std::ostream& out) = 0;

  /// What the link did in the last run, for its metrics.json ("dds"); its summary lines to `out`.
  virtual nlohmann::json report_link(std::ostream& out) const = 0;
};

}  // namespace ehlc::io
