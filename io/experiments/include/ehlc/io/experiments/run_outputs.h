// Internal to kind = "control": what a control run's files are made of once its ticks are
// recorded, shared by the offline run (experiments/src/control_experiment.cpp) and the recorder of a run over
// DDS (nodes/src/recorder.cpp), so that the same records give the same bytes: the starting model, the
// metrics' window, telemetry.csv and the figure, metrics.json and the report.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <ostream>
#include <string>
#include <vector>

#include "ehlc/io/experiments/control_plan.h"
#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/files/metrics.h"
#include "ehlc/io/rig/compensation_runtime.h"

namespace ehlc::io::detail {

// ---------------------------------------------------------------- the models

struct StartingModel {
  fuzzy::RuleBase model;
  std::size_t nulled = 0;  ///< rules nulled at random (null_fraction)
};

/// The compensator's starting model: trained, emptied or partly nulled as the run says (the P
/// regulator alone gets an empty placeholder).
StartingModel starting_model(const ControlRun& run, const control::CompensationLaw& law, Training& stage,
                             std::uint64_t seed);

/// The training stage first, once for every run of the plan that compensates; described on `out`.
void train(const ControlPlan& plan, Training& stage, std::ostream& out);

// ---------------------------------------------------------------- one run

/// A run's ticks and what the runtime reported of them.
struct Recording {
  CompensationResult result;
  std::vector<CompensationRecord> records;  ///< one per tick, gaps filled
  std::uint64_t lost = 0;                   ///< records the runtime dropped
  json dds;                                 ///< over DDS: what the link did (null otherwise)
};

/// The static dead-zone at each load, measured once.
const plant::DeadZone& dead_zone_at(std::map<double, plant::DeadZone>& measured, const plant::ActuatorParams& p);

/// The metrics' window of a run.
RunWindow run_window(const ControlRun& run, const plant::DeadZone& dz);

// ---------------------------------------------------------------- a run's files

/// "Fig. 23-25: <title>", the figures' title.
std::string figure_title(const ScenarioMeta& meta);

/// `dir`/telemetry.csv and figure.json, and figure.png unless o.plots is off.
void write_run_files(const std::filesystem::path& dir, const std::string& title, const ControlRun& run,
                     const std::vector<CompensationRecord>& records, const plant::DeadZone& dz,
                     const ExperimentOptions& o);

/// A run's metrics.json: its metrics, what the run was (describe_run) and what the runtime did
/// (snapshots, deadline misses, lost telemetry, the command hash, the link over DDS).
json run_metrics_json(const ControlMetrics& m, const ControlRun& run, const StartingModel& start,
                      const PlantConfig& rig, const plant::DeadZone& dz, const Recording& rec);

/// The run's lines of the report.
void report_run(const ControlRun& run, const ControlMetrics& m, const Recording& rec, std::size_t nulled,
                std::ostream& out);

}  // namespace ehlc::io::detail
