// The paper's experiments as scenarios (scenarios/*.toml, documented in docs/scenarios.md):
//
//   kind = "control"         the controllers on the runtime against the simulated actuator
//                            (Figs. 6/16, 17-19, 23-28, 31-32): a training stage, then one run
//                            per [[variant]], each with telemetry.csv, figure.png, metrics.json
//   kind = "model"           the fuzzy models offline on recorded runs (Figs. 7-8, 10, 12-14)
//   kind = "characteristic"  the actuator's v x omega characteristic (Figs. 29-30)
//
// Every run is deterministic: the same file gives the same bytes in every output but the
// timing figures.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "ehlc/io/base/config.h"
#include "ehlc/io/base/stop.h"
#include "ehlc/io/files/checkpoint.h"
#include "ehlc/io/files/names.h"
#include "ehlc/rt/safety.h"

namespace ehlc::io {

class RemotePlant;

/// What the paper reports for one of its figures ([[scenario.reported]]).
struct Reported {
  std::string figure;                      ///< "27"
  std::string says;                        ///< its words
  std::optional<double> envelope_percent;  ///< the steady-state error envelope read off its plot, if it gives one
};

/// The [scenario] table, common to every kind.
struct ScenarioMeta {
  std::string name;
  ScenarioKind kind = ScenarioKind::kControl;
  std::string figures;  ///< the paper's figures it reproduces, e.g. "23-25"
  std::string title;
  std::string paper;  ///< what the paper reports, in words
  std::string note;   ///< where this run departs from the paper, and why
  std::vector<Reported> reported;
  bool show_periods = false;  ///< the results table lists each run's error period by period
  std::uint64_t seed = 1;
  std::filesystem::path base_dir;  ///< relative paths in the file are resolved here
};

/// Reads [scenario]; the caller checks the remaining tables.
ScenarioMeta read_meta(const ConfigTable& root, std::filesystem::path base_dir);

/// [dds] of a control scenario: where its DDS nodes meet (`ehlc run --dds`, `ehlc plant-node`)
/// unless the command line says otherwise.
struct DdsPlacement {
  std::optional<int> domain;    ///< domain = 0..232
  std::optional<int> actuator;  ///< actuator = 0..65535, the axis
};
/// Reads [dds], refusing other keys (ConfigError naming them); empty when there is none.
DdsPlacement read_dds_placement(const ConfigTable& root);

struct TrainingRecordCache;  // scenario_parts.h

struct ExperimentOptions {
  std::filesystem::path out_dir;        ///< where the files are written (a staging directory: output_dir.h)
  std::filesystem::path shown_out_dir;  ///< the directory messages name; empty: out_dir
  std::filesystem::path plot_dir;       ///< io/plots
  bool plots = true;
  /// Multiplies every duration of the scenario (a quick version: 0.1); 1 = as written.
  double time_scale = 1.0;
  bool realtime_pacing = false;   ///< lockstep runs become real-time runs (periodic wake-ups)
  bool realtime_setup = false;    ///< fast thread SCHED_FIFO 80 on CPU 1, mlockall (implies real-time pacing)
  bool require_realtime = false;  ///< with realtime_setup: a refused setting throws rt::RealtimeRefused
  bool progress = true;           ///< a progress bar on a terminal
  /// Runs of a scenario at once where they are independent (a stability scenario's cases), on
  /// threads of their own; 0: one per core. The same output at any number (parallel.h).
  unsigned jobs = 0;
  bool check_only = false;  ///< read and check the whole file, run nothing, write nothing
  /// The most memory a run may need, computed from the scenario before it runs (memory_budget.h);
  /// 0: half the physical memory.
  std::uint64_t memory_budget_bytes = 0;
  std::string scenario_text;  ///< the file's text, for the run descriptions of a DDS run
  /// Control runs against a plant over DDS (`ehlc run --dds`) rather than the in-process
  /// simulator; not owned.
  RemotePlant* remote = nullptr;
  /// Only these runs ([[variant]] names); empty: all of them.
  std::vector<std::string> only_runs;
  /// A stop request (a signal): the run under way stops in order (its safe stop), the runs
  /// after it are not run. Not owned; may be null.
  StopFlag* stop = nullptr;
  /// Each control run's stop report, in order, where given (the command's exit code).
  std::vector<rt::StopReport>* stops = nullptr;
  /// --checkpoint and --resume (checkpoint.h): for one control run that compensates (the
  /// scenario's only run, or the one --run names); others are a ConfigError before anything runs.
  CheckpointOptions checkpoint;
  /// Each checkpointing run's saver report, where given (a failed save: exit 1 once written).
  std::vector<CheckpointReport>* checkpoints = nullptr;
  /// Training records to share with other experiments of the same [plant] and [training]
  /// (`training_key` says which: a stability scenario's cases); not owned, may be null.
  TrainingRecordCache* training_records = nullptr;
  std::string training_key;
};

/// Runs a scenario of kind control, model or characteristic (an engine demo is a ConfigError):
/// validates the whole file first (throws ConfigError naming the key, before anything is
/// written), then writes into options.out_dir and prints a report. Returns the scenario's
/// metrics, also written to out_dir/metrics.json.
nlohmann::json run_experiment(const ConfigTable& root, const ScenarioMeta& meta, const ExperimentOptions& options,
                              std::ostream& out);

}  // namespace ehlc::io
