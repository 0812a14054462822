#include "ehlc/io/engine_demo.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <ostream>

#include "ehlc/fuzzy/completion.h"
#include "ehlc/fuzzy/persistence.h"

namespace ehlc::io {

using namespace ehlc::fuzzy;
using namespace ehlc::training;

EngineDemoConfig read_engine_demo(const ConfigTable& root, std::string name, std::uint64_t seed) {
  EngineDemoConfig c;
  c.name = std::move(name);
  c.seed = seed;
  const ConfigTable data = root.table("data");
  c.function = parse_dataset(data.choice("function", {"pump-inverse", "smooth3"}));
  c.train_samples = static_cast<std::size_t>(data.integer("train_samples", 1, 100'000'000));
  c.test_samples = static_cast<std::size_t>(data.integer("test_samples", 1, 10'000'000));
  c.noise_std = data.number_or("noise_std", 0.0, 0.0, 1e9);
  data.reject_unknown_keys();

  const ConfigTable model = root.table("model");
  const auto sets = model.integers("sets", static_cast<std::int64_t>(kMinSetsPerInput),
                                   static_cast<std::int64_t>(kMaxSetsPerInput));
  if (sets.size() != 3) throw ConfigError(model.where("sets") + " must list 3 set counts, one per input");
  for (const auto s : sets) c.sets.push_back(static_cast<std::size_t>(s));
  c.method = model.choice_or("method", "wang-mendel", {"wang-mendel", "weighted-average"}) == "wang-mendel"
                 ? ExtractionMethod::kWangMendel
                 : ExtractionMethod::kWeightedAverage;
  c.null_policy = model.choice_or("null_policy", "exclude", {"exclude", "as-zero"}) == "exclude"
                      ? NullPolicy::kExclude
                      : NullPolicy::kAsZero;
  c.complete = model.boolean_or("complete", true);
  model.reject_unknown_keys();

  const ConfigTable online = root.table("online");
  c.load_factor = online.number("load_factor", 0.1, 10.0);
  c.online_samples = static_cast<std::size_t>(online.integer("samples", 0, 100'000'000));
  c.learning.forgetting = online.number_or("forgetting", 0.95, 1e-6, 1.0);
  c.learning.assignment = online.choice_or("assignment", "all-active", {"all-active", "winner"}) == "winner"
                              ? Assignment::kWinner
                              : Assignment::kAllActive;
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

}  // namespace

void run_engine_demo(const EngineDemoConfig& c, const std::filesystem::path& dir, std::ostream& out) {
  const std::string unit = c.function == Dataset::kPumpInverse ? " rad/s" : "";
  const GeneratedData train = generate({c.function, c.train_samples, c.noise_std, 1.0, c.seed});
  // Held-out points without noise: the error is against the true function.
  const GeneratedData test = generate({c.function, c.test_samples, 0.0, 1.0, c.seed + 1});
  RuleBase rb = make_rule_base(c);
  const auto names = dataset_inputs(c.function);

  out << std::fixed << std::setprecision(2);
  out << "data    " << dataset_name(c.function) << ": " << c.train_samples << " training samples (noise "
      << c.noise_std << unit << "), " << c.test_samples << " held out\n";
  out << "model   " << rb.output_name() << " = h*(" << names[0] << ", " << names[1] << ", " << names[2] << "): "
      << c.sets[0] << " x " << c.sets[1] << " x " << c.sets[2] << " sets, " << rb.cell_count() << " rules\n";

  const ExtractionReport ext = extract(rb, train.inputs, train.outputs, {c.method, Assignment::kAllActive});
  const std::size_t nulls = rb.null_count();
  out << "train   " << (c.method == ExtractionMethod::kWangMendel ? "Wang-Mendel" : "weighted average") << ": "
      << ext.rules_created << " rules from " << ext.samples << " samples";
  if (c.method == ExtractionMethod::kWangMendel) out << " (" << ext.conflicts << " conflicts resolved by degree)";
  out << "; " << nulls << " cells left null\n";
  std::size_t defined = 0;
  const double rms_trained = rms_error(rb, test.inputs, test.outputs, &defined);
  CompletionReport fill;
  if (c.complete && nulls > 0) {
    fill = complete_by_interpolation(rb);
    out << "fill    interpolation filled " << fill.filled << " null rules in " << fill.waves << " wave"
        << (fill.waves == 1 ? "" : "s") << "; " << fill.remaining << " left\n";
  }
  std::size_t defined_after = 0;
  const double rms = rms_error(rb, test.inputs, test.outputs, &defined_after);
  const double span = output_span(test);
  out << "test    held-out RMS error " << rms << unit << " (" << 100.0 * rms / span << " % of the output span "
      << span << unit << "), defined on " << defined_after << " of " << c.test_samples << " points\n";

  if (c.function == Dataset::kPumpInverse) {
    // What the model learnt about the dead-zone: the compensation over piston speed at mid-stroke.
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

  std::filesystem::create_directories(dir);
  save_rule_base(rb, dir / "model.ehlc");
  {
    std::ofstream fll(dir / "model.fll");
    fll << to_fll(rb, c.name);
    if (!fll) throw std::runtime_error("cannot write " + (dir / "model.fll").string());
  }

  // The dynamics change; the trained model is now wrong until online learning follows.
  const GeneratedData changed_test = generate({c.function, c.test_samples, 0.0, c.load_factor, c.seed + 2});
  const GeneratedData stream = generate({c.function, c.online_samples, c.noise_std, c.load_factor, c.seed + 3});
  const double before = rms_error(rb, changed_test.inputs, changed_test.outputs);
  const OnlineLearner learner(c.learning);
  std::size_t created = 0;
  for (Eigen::Index m = 0; m < stream.inputs.rows(); ++m) {
    const UpdateStats s = learner.update(rb, std::span<const double>(stream.inputs.data() + 3 * m, 3), stream.outputs[m]);
    created += s.created;
  }
  const double after = rms_error(rb, changed_test.inputs, changed_test.outputs);
  out << "online  dynamics x" << c.load_factor << ": RMS error " << before << unit << " before, " << after << unit
      << " after " << c.online_samples << " online samples (" << std::setprecision(1) << before / after
      << "x lower; forgetting " << std::setprecision(3) << c.learning.forgetting << ")\n";

  save_rule_base(rb, dir / "model-relearnt.ehlc");
  nlohmann::json m;
  m["scenario"] = c.name;
  m["dataset"] = std::string(dataset_name(c.function));
  m["cells"] = rb.cell_count();
  m["train"] = {{"samples", ext.samples},        {"rules_created", ext.rules_created},
                {"null_after_training", nulls},   {"rms_error_before_fill", rms_trained},
                {"defined_before_fill", defined}, {"interpolated", fill.filled}};
  m["test"] = {{"rms_error", rms}, {"rms_error_percent_of_span", 100.0 * rms / span}, {"defined", defined_after}};
  m["online"] = {{"load_factor", c.load_factor},  {"samples", c.online_samples}, {"rms_error_before", before},
                 {"rms_error_after", after},      {"rules_created", created},    {"forgetting", c.learning.forgetting}};
  {
    std::ofstream js(dir / "metrics.json");
    js << m.dump(2) << "\n";
    if (!js) throw std::runtime_error("cannot write " + (dir / "metrics.json").string());
  }
  out << "saved   " << (dir / "model.ehlc").string() << " (trained), model.fll (the same for fuzzylite),\n"
      << "        model-relearnt.ehlc (after online learning), metrics.json\n";
}

}  // namespace ehlc::io
