// The engine demo: a fuzzy inverse model trained on a generated data set, completed, tested on
// held-out points, saved, then relearnt online after the dynamics change.
#include "ehlc/io/experiments/engine_demo.h"

#include "ehlc/io/base/text_file.h"

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <stdexcept>

#include "ehlc/fuzzy/completion.h"
#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/files/names.h"

namespace ehlc::io {

using namespace ehlc::fuzzy;
using namespace ehlc::training;

EngineDemoConfig read_engine_demo(const ConfigTable& root, std::string name, std::uint64_t seed) {
  EngineDemoConfig c;
  c.name = std::move(name);
  c.seed = seed;
  const ConfigTable data = root.table("data");
  c.function = data.choice("function", kDatasetNames);
  c.train_samples = static_cast<std::size_t>(data.integer("train_samples", 1, 100'000'000));
  c.test_samples = static_cast<std::size_t>(data.integer("test_samples", 1, 10'000'000));
  c.noise_std = data.number_or("noise_std", 0.0, 0.0, 1e9);
  data.reject_unknown_keys();

  const ConfigTable model = root.table("model");
  const auto sets =
      model.integers("sets", static_cast<std::int64_t>(kMinSetsPerInput), static_cast<std::int64_t>(kMaxSetsPerInput));
  if (sets.size() != 3) throw ConfigError(model.where("sets") + " must list 3 set counts, one per input");
  for (const auto s : sets) c.sets.push_back(static_cast<std::size_t>(s));
  c.method = model.choice_or("method", ExtractionMethod::kWangMendel, kExtractionMethodNames);
  c.null_policy = model.choice_or("null_policy", NullPolicy::kExclude, kNullPolicyNames);
  c.complete = model.boolean_or("complete", true);
  model.reject_unknown_keys();

  const ConfigTable online = root.table("online");
  c.load_factor = online.number("load_factor", 0.1, 10.0);
  c.online_samples = static_cast<std::size_t>(online.integer("samples", 0, 100'000'000));
  c.learning.forgetting = online.number_or("forgetting", 0.95, 1e-6, 1.0);
  c.learning.assignment = online.choice_or("assignment", Assignment::kAllActive, kAssignmentNames);
  online.reject_unknown_keys();
  return c;
}

namespace {

RuleBase make_rule_base(const EngineDemoConfig& c) {
  const auto names = dataset_inputs(c.function);
  const auto ranges = dataset_ranges(c.function);
  std::vector<Partition> inputs;
  for (std::size_t j = 0; j < 3; ++j) {
    inputs.push_back(Partition::uniform(std::string(names[j]), ranges[j].min, ranges[j].max, c.sets[j]));
  }
  return RuleBase(std::move(inputs), std::string(dataset_output(c.function)), c.null_policy);
}

double output_span(const GeneratedData& d) { return d.outputs.maxCoeff() - d.outputs.minCoeff(); }

std::string unit_of(const EngineDemoConfig& c) { return c.function == Dataset::kPumpInverse ? " rad/s" : ""; }

// What each stage found, for the report and metrics.json.
struct DemoFigures {
  ExtractionReport extraction;
  std::size_t nulls = 0;  ///< cells left null by training
  double rms_trained = 0.0;
  std::size_t defined_trained = 0;
  CompletionReport fill;
  double rms = 0.0;  ///< on the held-out points, after completion
  std::size_t defined = 0;
  double span = 0.0;
  double rms_before_change = 0.0;  ///< on the changed dynamics, before and after online learning
  double rms_after_change = 0.0;
  std::size_t created_online = 0;
};

void describe_setup(const EngineDemoConfig& c, const RuleBase& rb, std::ostream& out) {
  const auto names = dataset_inputs(c.function);
  out << "data    " << name_of(kDatasetNames, c.function) << ": " << c.train_samples << " training samples (noise "
      << c.noise_std << unit_of(c) << "), " << c.test_samples << " held out\n";
  out << "model   " << rb.output_name() << " = h*(" << names[0] << ", " << names[1] << ", " << names[2]
      << "): " << c.sets[0] << " x " << c.sets[1] << " x " << c.sets[2] << " sets, " << rb.cell_count() << " rules\n";
}

// Extraction from the training samples, completion, and the error on held-out points.
void train(const EngineDemoConfig& c, RuleBase& rb, DemoFigures& f, std::ostream& out) {
  const GeneratedData train = generate({c.function, c.train_samples, c.noise_std, 1.0, c.seed});
  // Held-out points without noise: the error is against the true function.
  const GeneratedData test = generate({c.function, c.test_samples, 0.0, 1.0, c.seed + 1});
  f.extraction = extract(rb, train.inputs, train.outputs, {c.method, Assignment::kAllActive});
  f.nulls = rb.null_count();
  out << "train   " << (c.method == ExtractionMethod::kWangMendel ? "Wang-Mendel" : "weighted average") << ": "
      << f.extraction.rules_created << " rules from " << f.extraction.samples << " samples";
  if (c.method == ExtractionMethod::kWangMendel)
    out << " (" << f.extraction.conflicts << " conflicts resolved by degree)";
  out << "; " << f.nulls << " cells left null\n";
  f.rms_trained = rms_error(rb, test.inputs, test.outputs, &f.defined_trained);
  if (c.complete && f.nulls > 0) {
    f.fill = complete_by_interpolation(rb);
    out << "fill    interpolation filled " << f.fill.filled << " null rules in " << f.fill.waves << " wave"
        << (f.fill.waves == 1 ? "" : "s") << "; " << f.fill.remaining << " left\n";
  }
  f.rms = rms_error(rb, test.inputs, test.outputs, &f.defined);
  f.span = output_span(test);
  out << "test    held-out RMS error " << f.rms << unit_of(c) << " (" << 100.0 * f.rms / f.span
      << " % of the output span " << f.span << unit_of(c) << "), defined on " << f.defined << " of " << c.test_samples
      << " points\n";
}

// What the model learnt about the dead-zone: the compensation over piston speed at mid-stroke.
void describe_dead_zone(const EngineDemoConfig& c, const RuleBase& rb, std::ostream& out) {
  if (c.function != Dataset::kPumpInverse) return;
  out << "learnt  pump speed for piston speed v, at y_ref = y = 0.125 m (model vs true, rad/s):\n";
  out << "        v [mm/s]";
  const double speeds[] = {-40.0, -10.0, -2.0, -0.5, 0.5, 2.0, 10.0, 40.0};
  for (const double v : speeds) out << std::setw(9) << v;
  out << "\n        model   ";
  for (const double v : speeds) {
    const std::array<double, 3> x{0.125, v / 1000.0, 0.125};
    out << std::setw(9) << rb.infer(x).value;
  }
  out << "\n        true    ";
  for (const double v : speeds) out << std::setw(9) << dataset_value(c.function, 0.125, v / 1000.0, 0.125);
  out << "\n";
}

void save_trained(const EngineDemoConfig& c, const RuleBase& rb, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  save_rule_base(rb, dir / "model.ehlc");
  write_text_file_atomically(dir / "model.fll", to_fll(rb, c.name));
}

// The dynamics change; the trained model is now wrong until online learning follows.
void relearn_online(const EngineDemoConfig& c, RuleBase& rb, DemoFigures& f, std::ostream& out) {
  const GeneratedData changed_test = generate({c.function, c.test_samples, 0.0, c.load_factor, c.seed + 2});
  const GeneratedData stream = generate({c.function, c.online_samples, c.noise_std, c.load_factor, c.seed + 3});
  f.rms_before_change = rms_error(rb, changed_test.inputs, changed_test.outputs);
  const OnlineLearner learner(c.learning);
  for (Eigen::Index m = 0; m < stream.inputs.rows(); ++m) {
    const UpdateStats s =
        learner.update(rb, std::span<const double>(stream.inputs.data() + 3 * m, 3), stream.outputs[m]);
    f.created_online += s.created;
  }
  f.rms_after_change = rms_error(rb, changed_test.inputs, changed_test.outputs);
  out << "online  dynamics x" << c.load_factor << ": RMS error " << f.rms_before_change << unit_of(c) << " before, "
      << f.rms_after_change << unit_of(c) << " after " << c.online_samples << " online samples ("
      << std::setprecision(1) << f.rms_before_change / f.rms_after_change << "x lower; forgetting "
      << std::setprecision(3) << c.learning.forgetting << ")\n";
}

void write_metrics(const EngineDemoConfig& c, const RuleBase& rb, const DemoFigures& f,
                   const std::filesystem::path& dir) {
  nlohmann::json m;
  m["scenario"] = c.name;
  m["dataset"] = name_of(kDatasetNames, c.function);
  m["cells"] = rb.cell_count();
  m["train"] = {{"samples", f.extraction.samples},          {"rules_created", f.extraction.rules_created},
                {"null_after_training", f.nulls},           {"rms_error_before_fill", f.rms_trained},
                {"defined_before_fill", f.defined_trained}, {"interpolated", f.fill.filled}};
  m["test"] = {{"rms_error", f.rms}, {"rms_error_percent_of_span", 100.0 * f.rms / f.span}, {"defined", f.defined}};
  m["online"] = {{"load_factor", c.load_factor},
                 {"samples", c.online_samples},
                 {"rms_error_before", f.rms_before_change},
                 {"rms_error_after", f.rms_after_change},
                 {"rules_created", f.created_online},
                 {"forgetting", c.learning.forgetting}};
  write_text_file_atomically(dir / "metrics.json", m.dump(2) + "\n");
}

}  // namespace

void run_engine_demo(const EngineDemoConfig& c, const std::filesystem::path& dir, std::ostream& out,
                     const std::filesystem::path& shown_dir) {
  RuleBase rb = make_rule_base(c);
  DemoFigures f;
  out << std::fixed << std::setprecision(2);
  describe_setup(c, rb, out);
  train(c, rb, f, out);
  describe_dead_zone(c, rb, out);
  save_trained(c, rb, dir);
  relearn_online(c, rb, f, out);
  save_rule_base(rb, dir / "model-relearnt.ehlc");
  write_metrics(c, rb, f, dir);
  out << "saved   " << ((shown_dir.empty() ? dir : shown_dir) / "model.ehlc").string()
      << " (trained), model.fll (the same for fuzzylite),\n"
      << "        model-relearnt.ehlc (after online learning), metrics.json\n";
}

}  // namespace ehlc::io
