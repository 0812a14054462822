// Cost of simulating the actuator: one second of plant time (1000 control periods of 1 ms,
// ten 0.1 ms sub-steps each) under P control with a sine reference, for the default rig and
// the heavy, hot, drifting one. Ends with `figure <name> <value> <unit>` lines (medians).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <string>

#include "baseline.h"
#include "ehlc/control/p_regulator.h"
#include "ehlc/control/reference.h"
#include "ehlc/plant/actuator.h"
#include "median_reporter.h"

namespace {

using namespace ehlc::plant;
using ehlc::control::PRegulator;
using ehlc::control::Reference;

void simulate_one_second(benchmark::State& state, const ActuatorParams& params, const ActuatorDrift& drift) {
  Actuator plant(params, drift);
  const PRegulator regulator;
  const Reference reference;
  plant.reset(reference.centre_m);
  double t = 0.0;
  for (auto _ : state) {
    for (int k = 0; k < 1000; ++k) {
      const SensorSample s = plant.measure();
      plant.step(regulator.command(reference.at(t), s.y_m), 1e-3);
      t += 1e-3;
    }
    benchmark::DoNotOptimize(plant.state());
  }
}

void BM_PlantSecondDefault(benchmark::State& state) { simulate_one_second(state, ActuatorParams{}, ActuatorDrift{}); }

void BM_PlantSecondHeavyDrifting(benchmark::State& state) {
  ActuatorParams p;
  p.load_mass_kg = 60;
  ActuatorDrift d;
  d.enabled = true;
  d.duration_s = 600;
  simulate_one_second(state, p, d);
}

BENCHMARK(BM_PlantSecondDefault)->Unit(benchmark::kMillisecond)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_PlantSecondHeavyDrifting)->Unit(benchmark::kMillisecond)->Repetitions(7)->ReportAggregatesOnly(true);

}  // namespace

int main(int argc, char** argv) {
  ehlc::bench::MedianReporter reporter;
  if (!ehlc::bench::run_benchmarks(argc, argv, reporter)) return 1;
  for (const char* name : {"BM_PlantSecondDefault", "BM_PlantSecondHeavyDrifting"}) {
    const double ms = reporter.median_ns(name) / 1e6;
    const char* figure =
        std::string(name) == "BM_PlantSecondDefault" ? "plant_second_default" : "plant_second_heavy_drifting";
    std::printf("figure %s %.3f ms\n", figure, ms);
    std::printf("figure %s_speedup_vs_real_time %.0f x\n", figure, 1000.0 / ms);
  }
  namespace b = ehlc::bench::baseline;
  b::print_speedup("plant_second_default", b::kPlantSecondDefaultNs, reporter.median_ns("BM_PlantSecondDefault"));
  return 0;
}
