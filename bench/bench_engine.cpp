// Benchmarks of the fuzzy engine's hot path for the paper's model size (3 inputs x 15 sets):
// sparse inference, the per-sample online update, and the same rule base evaluated by
// fuzzylite's Engine::process() in the same run, as the peer the speed is judged against.
//
// Output: Google Benchmark's table, then one `figure <name> <value> <unit>` line per
// headline figure (medians over the repetitions).
#include <benchmark/benchmark.h>
#include <fl/Headers.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "baseline.h"
#include "ehlc/fuzzy/completion.h"
#include "ehlc/fuzzy/extraction.h"
#include "ehlc/fuzzy/online_learner.h"
#include "ehlc/fuzzy/persistence.h"
#include "ehlc/numeric/random.h"
#include "median_reporter.h"

namespace {

using namespace ehlc::fuzzy;
using ehlc::numeric::Random;

constexpr std::size_t kSets = 15;
constexpr std::size_t kPoints = 4096;  // distinct inputs cycled through, so branches and caches see variety

double target(double a, double b, double c) { return std::sin(1.5 * a) + 0.5 * b * b - 0.3 * a * c + 0.2 * c; }

struct Fixture {
  RuleBase rules{{Partition::uniform("y_ref", -1.0, 1.0, kSets), Partition::uniform("v", -1.0, 1.0, kSets),
                  Partition::uniform("y", -1.0, 1.0, kSets)},
                 "omega"};
  std::vector<double> points;  // kPoints x 3, slightly wider than the range
  std::vector<double> outputs;

  Fixture() {
    Random rng(2024);
    const std::size_t train = 60 * rules.cell_count();
    SampleMatrix x(static_cast<Eigen::Index>(train), 3);
    Eigen::VectorXd u(static_cast<Eigen::Index>(train));
    for (Eigen::Index m = 0; m < x.rows(); ++m) {
      for (Eigen::Index j = 0; j < 3; ++j) x(m, j) = rng.uniform(-1.0, 1.0);
      u[m] = target(x(m, 0), x(m, 1), x(m, 2));
    }
    extract(rules, x, u);
    for (std::size_t i = 0; i < kPoints; ++i) {
      for (int j = 0; j < 3; ++j) points.push_back(rng.uniform(-1.1, 1.1));
      outputs.push_back(target(points[3 * i], points[3 * i + 1], points[3 * i + 2]));
    }
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

void BM_EngineInfer(benchmark::State& state) {
  const Fixture& f = fixture();
  std::size_t i = 0;
  for (auto _ : state) {
    const Inference r = f.rules.infer(std::span<const double>(f.points.data() + 3 * i, 3));
    benchmark::DoNotOptimize(r);
    i = (i + 1) % kPoints;
  }
}

// The same model with a quarter of its rules nulled (the paper's incomplete model): most
// inferences then touch a null rule and take the general path.
void BM_EngineInferIncomplete(benchmark::State& state) {
  const Fixture& f = fixture();
  RuleBase rules = f.rules;
  perturb_to_null(rules, 0.25, 7);
  std::size_t i = 0;
  for (auto _ : state) {
    const Inference r = rules.infer(std::span<const double>(f.points.data() + 3 * i, 3));
    benchmark::DoNotOptimize(r);
    i = (i + 1) % kPoints;
  }
}

void BM_EngineUpdate(benchmark::State& state) {
  const Fixture& f = fixture();
  RuleBase rules = f.rules;
  const OnlineLearner learner(LearningConfig{});
  std::size_t i = 0;
  for (auto _ : state) {
    const UpdateStats s = learner.update(rules, std::span<const double>(f.points.data() + 3 * i, 3), f.outputs[i]);
    benchmark::DoNotOptimize(s);
    i = (i + 1) % kPoints;
  }
}

void BM_FuzzyliteProcess(benchmark::State& state) {
  const Fixture& f = fixture();
  std::unique_ptr<fl::Engine> engine(fl::FllImporter().fromString(to_fll(f.rules)));
  fl::InputVariable* in[3] = {engine->getInputVariable(0), engine->getInputVariable(1), engine->getInputVariable(2)};
  fl::OutputVariable* out = engine->getOutputVariable(0);
  std::size_t i = 0;
  for (auto _ : state) {
    for (int j = 0; j < 3; ++j) in[j]->setValue(f.points[3 * i + static_cast<std::size_t>(j)]);
    engine->process();
    benchmark::DoNotOptimize(out->getValue());
    i = (i + 1) % kPoints;
  }
}

constexpr int kRepetitions = 7;
BENCHMARK(BM_EngineInfer)->Repetitions(kRepetitions)->ReportAggregatesOnly(true);
BENCHMARK(BM_EngineInferIncomplete)->Repetitions(kRepetitions)->ReportAggregatesOnly(true);
BENCHMARK(BM_EngineUpdate)->Repetitions(kRepetitions)->ReportAggregatesOnly(true);
BENCHMARK(BM_FuzzyliteProcess)->Repetitions(kRepetitions)->ReportAggregatesOnly(true)->MinTime(0.2);

}  // namespace

int main(int argc, char** argv) {
  ehlc::bench::MedianReporter reporter;
  if (!ehlc::bench::run_benchmarks(argc, argv, reporter)) return 1;
  auto get = [&](const char* name) { return reporter.median_ns(name); };
  const double infer = get("BM_EngineInfer");
  const double incomplete = get("BM_EngineInferIncomplete");
  const double update = get("BM_EngineUpdate");
  const double fuzzylite = get("BM_FuzzyliteProcess");
  if (infer > 0) std::printf("figure engine_infer_median %.2f ns\n", infer);
  if (incomplete > 0) std::printf("figure engine_infer_incomplete_median %.2f ns\n", incomplete);
  if (update > 0) std::printf("figure engine_update_median %.2f ns\n", update);
  if (fuzzylite > 0) std::printf("figure fuzzylite_process_median %.1f ns\n", fuzzylite);
  if (infer > 0 && fuzzylite > 0) std::printf("figure engine_speedup_vs_fuzzylite %.0f x\n", fuzzylite / infer);
  namespace b = ehlc::bench::baseline;
  b::print_speedup("engine_infer", b::kEngineInferNs, infer);
  b::print_speedup("engine_infer_incomplete", b::kEngineInferIncompleteNs, incomplete);
  b::print_speedup("fuzzylite", b::kFuzzyliteProcessNs, fuzzylite);  // the machine's own speed-up
  return 0;
}
