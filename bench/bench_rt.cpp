// Costs on the fast thread's path: one control tick (snapshot take, sensor read, inference of
// a 3-input x 15-set compensator, P regulator, command write, sample push to the learner's
// ring), the same tick for direct compensation (g*, 3 x 15 sets) and for the compensator with
// the load pressure as a fourth input (15^4 rules, 16 active), and the snapshot exchange itself: publish (the learner
// copying a 15^3 rule base into the free slot, then the reader's take) and the take of an unchanged snapshot. The plant
// here is a stub that returns fixed sensors and drops the command, so the tick is measured without the simulator. Also
// what a checkpoint costs the learner per snapshot (io/files/checkpoint.h: the copy into the saver's triple buffer,
// with the saver thread running). Ends with `figure` lines (medians).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "baseline.h"
#include "ehlc/control/compensation.h"
#include "ehlc/control/reference.h"
#include "ehlc/fuzzy/extraction.h"
#include "ehlc/io/files/checkpoint.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/detail/fast_tick.h"
#include "ehlc/rt/snapshot_buffer.h"
#include "ehlc/rt/spsc_ring.h"
#include "ehlc/training/datasets.h"
#include "median_reporter.h"

namespace {

using namespace ehlc;

class StubPlant final : public rt::PlantIo {
 public:
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    out.sequence = tick;
    out.y_m = 0.1 + 1e-6 * static_cast<double>(tick % 1000);
    out.v_m_s = 0.01;
    out.omega_rad_s = 30.0;
    out.valid =
        control::kSignalPosition | control::kSignalVelocity | control::kSignalMotorSpeed | control::kSignalLoadPressure;
    return true;
  }
  void write_from_rt(std::uint64_t, const control::Command& command) noexcept override {
    last = command.omega_ref_rad_s;
  }
  double last = 0.0;
};

// The reference evaluated per tick, as the experiments' setpoint source does.
class SineSetpoints final : public rt::SetpointSource {
 public:
  control::Setpoint setpoint_from_rt(std::uint64_t tick) noexcept override {
    return reference_.setpoint(static_cast<double>(tick) * 1e-3);
  }

 private:
  control::Reference reference_;
};

struct Snapshot {
  fuzzy::RuleBase rules;
  std::uint64_t version = 0;
};

fuzzy::RuleBase trained_compensator() {
  fuzzy::RuleBase rb = io::default_compensator();
  const training::GeneratedData d = training::generate({training::Dataset::kPumpInverse, 200000, 1.0, 1.0, 7});
  fuzzy::extract(rb, d.inputs, d.outputs);
  return rb;
}

const fuzzy::RuleBase& compensator() {
  static const fuzzy::RuleBase rb = trained_compensator();
  return rb;
}

// A complete model (every rule learnt or interpolated, as after training) of n inputs x 15 sets.
fuzzy::RuleBase filled_model(std::size_t inputs, double lo, double hi) {
  std::vector<fuzzy::Partition> p;
  for (std::size_t j = 0; j < inputs; ++j) p.push_back(fuzzy::Partition::uniform("x" + std::to_string(j), lo, hi, 15));
  fuzzy::RuleBase rb(std::move(p), "u");
  for (std::uint32_t c = 0; c < rb.cell_count(); ++c) rb.set_rule(c, 0.1 + 1e-6 * static_cast<double>(c % 977), 1.0F);
  return rb;
}

using Record = rt::TickRecord<control::CompensationSample>;

void control_ticks(benchmark::State& state, const control::CompensationConfig& config, const fuzzy::RuleBase& model) {
  StubPlant plant;
  SineSetpoints setpoints;
  const control::CompensationLaw law(config);
  // The supervisor as the real-time loop runs it (frame, setpoint and command checks), its
  // watchdogs the defaults'; the stub's frames keep the axis running.
  rt::LoopConfig loop;
  loop.mode = rt::Mode::kRealtime;
  rt::detail::Supervisor supervisor(rt::SafetyConfig{}, loop, nullptr, nullptr);
  rt::detail::FastTick<control::CompensationLaw> tick(law, plant, setpoints, supervisor);
  rt::SnapshotBuffer<Snapshot> buffer(Snapshot{model, 0});
  auto ring = std::make_unique<rt::SpscRing<Record, 8192>>();
  rt::LoopStats stats;
  std::uint64_t t = 0;
  Record spare;
  for (auto _ : state) {
    const Snapshot& s = buffer.take_from_rt();
    tick.read_from_rt(t, stats);
    Record* slot = ring->try_claim();  // the record written in its slot, as the fast loop does
    tick.write_from_rt(tick.feedforward_from_rt(s.rules), s.rules, s.version, slot != nullptr ? *slot : spare);
    if (slot != nullptr) ring->publish();
    benchmark::DoNotOptimize(slot);
    if ((t & 4095U) == 4095U) {  // drain outside the measured path now and then, as the learner would
      state.PauseTiming();
      while (ring->try_pop()) {
      }
      state.ResumeTiming();
    }
    ++t;
  }
  if (!supervisor.running()) state.SkipWithError("the axis stopped: the bench measured stopped ticks");
}

void BM_ControlTick(benchmark::State& state) { control_ticks(state, control::CompensationConfig{}, compensator()); }

void BM_ControlTickDirect(benchmark::State& state) {
  control::CompensationConfig c;
  c.topology = control::Topology::kDirect;
  static const fuzzy::RuleBase g = filled_model(3, -160.0, 160.0);
  control_ticks(state, c, g);
}

void BM_ControlTickWithPressure(benchmark::State& state) {
  control::CompensationConfig c;
  c.load_pressure_input = true;
  static const fuzzy::RuleBase h = filled_model(4, -1.0, 1.0);
  control_ticks(state, c, h);
}

// ---- the tick's parts, each alone, so that a regression is found by a figure, not a guess.
// The same stub plant, sine setpoints, supervisor and trained compensator as BM_ControlTick;
// where a part needs the tick's inputs, kInputs ticks' worth are made first (read as the tick
// reads them) and cycled through, so that each measured call sees inputs that move as the
// tick's do.

constexpr std::size_t kInputs = 4096;

// A setpoint source with nothing to compute: the frame's part without the setpoint's.
class FixedSetpoints final : public rt::SetpointSource {
 public:
  control::Setpoint setpoint_from_rt(std::uint64_t) noexcept override { return {0.125, 0.0, 0.0, true, true}; }
};

struct TickParts {
  StubPlant plant;
  SineSetpoints setpoints;
  control::CompensationLaw law{control::CompensationConfig{}};
  rt::LoopConfig loop = [] {
    rt::LoopConfig l;
    l.mode = rt::Mode::kRealtime;
    return l;
  }();
  rt::detail::Supervisor supervisor{rt::SafetyConfig{}, loop, nullptr, nullptr};
  rt::detail::FastTick<control::CompensationLaw> tick{law, plant, setpoints, supervisor};
  std::vector<control::TickInput> inputs;
  std::vector<control::Feedforward> feedforwards;
  std::vector<control::LawStep<control::CompensationSample>> steps;

  TickParts() {
    rt::LoopStats stats;
    for (std::uint64_t t = 0; t < kInputs; ++t) {
      tick.read_from_rt(t, stats);
      inputs.push_back(tick.input());
      feedforwards.push_back(law.feedforward_from_rt(inputs.back(), compensator()));
      law.command_from_rt(inputs.back(), feedforwards.back(), steps.emplace_back());
    }
  }
};

void BM_TickPartSetpoint(benchmark::State& state) {
  SineSetpoints setpoints;
  std::uint64_t t = 0;
  for (auto _ : state) benchmark::DoNotOptimize(setpoints.setpoint_from_rt(t++));
}

// The plant's frame read, the law's frame check, the supervisor's frame, setpoint and state
// checks: read_from_rt with a setpoint that costs nothing.
void BM_TickPartFrame(benchmark::State& state) {
  StubPlant plant;
  FixedSetpoints setpoints;
  const control::CompensationLaw law{control::CompensationConfig{}};
  rt::LoopConfig loop;
  loop.mode = rt::Mode::kRealtime;
  rt::detail::Supervisor supervisor(rt::SafetyConfig{}, loop, nullptr, nullptr);
  rt::detail::FastTick<control::CompensationLaw> tick(law, plant, setpoints, supervisor);
  rt::LoopStats stats;
  std::uint64_t t = 0;
  for (auto _ : state) {
    tick.read_from_rt(t++, stats);
    benchmark::DoNotOptimize(tick.input());
  }
}

void BM_TickPartInference(benchmark::State& state) {
  const TickParts p;
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(p.law.feedforward_from_rt(p.inputs[i++ & (kInputs - 1)], compensator()));
}

// The P regulator and the compensation's sum, from the inference's result.
void BM_TickPartLaw(benchmark::State& state) {
  const TickParts p;
  control::LawStep<control::CompensationSample> step;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & (kInputs - 1);
    p.law.command_from_rt(p.inputs[k], p.feedforwards[k], step);
    benchmark::DoNotOptimize(step);
  }
}

// The supervisor's check of the command and the plant's write.
void BM_TickPartCommand(benchmark::State& state) {
  TickParts p;
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & (kInputs - 1);
    const control::Command c = p.supervisor.final_command_from_rt(p.inputs[k].tick, p.steps[k].command);
    p.plant.write_from_rt(p.inputs[k].tick, c);
    benchmark::DoNotOptimize(c);
  }
}

// The tick's record written in the learner ring's slot and handed on (drained now and then,
// unmeasured): the slot claimed, the law's step (the law writes it there in the tick) and the
// record's own fields, the slot published.
void BM_TickPartRecord(benchmark::State& state) {
  const TickParts p;
  auto ring = std::make_unique<rt::SpscRing<Record, 8192>>();
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i & (kInputs - 1);
    Record* slot = ring->try_claim();
    if (slot != nullptr) {
      static_cast<control::LawStep<control::CompensationSample>&>(*slot) = p.steps[k];
      slot->tick = p.inputs[k].tick;
      slot->model_version = 0;
      slot->state = rt::AxisState::kRunning;
      slot->skipped_before = 0;
      ring->publish();
    }
    benchmark::DoNotOptimize(slot);
    if ((++i & 4095U) == 0) {
      state.PauseTiming();
      while (ring->try_pop()) {
      }
      state.ResumeTiming();
    }
  }
}

void BM_SnapshotPublish(benchmark::State& state) {
  rt::SnapshotBuffer<Snapshot> buffer(Snapshot{compensator(), 0});
  const fuzzy::RuleBase& rules = compensator();
  std::uint64_t v = 0;
  for (auto _ : state) {
    Snapshot* slot = buffer.write_slot(std::chrono::seconds(1));
    slot->rules = rules;
    slot->version = ++v;
    buffer.publish();
    // The reader takes it (a few ns, included), so the next publish need not wait.
    benchmark::DoNotOptimize(&buffer.take_from_rt());
  }
}

// The publish's floor: its rule table's bytes (15^3 rules x 16 B) copied alone, memcpy between
// two tables allocated as the rule base's are, what any full copy of the snapshot pays.
void BM_SnapshotCopyFloor(benchmark::State& state) {
  const std::size_t bytes = compensator().cell_count() * sizeof(fuzzy::Rule);
  std::vector<fuzzy::Rule, fuzzy::CacheLineAllocator<fuzzy::Rule>> from(compensator().cell_count());
  std::vector<fuzzy::Rule, fuzzy::CacheLineAllocator<fuzzy::Rule>> to(compensator().cell_count());
  for (auto _ : state) {
    std::memcpy(to.data(), from.data(), bytes);
    benchmark::DoNotOptimize(to.data());
    benchmark::ClobberMemory();
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(bytes));
}

// The fast thread's take when nothing new was published: what it pays on almost every tick.
void BM_SnapshotTake(benchmark::State& state) {
  rt::SnapshotBuffer<Snapshot> buffer(Snapshot{compensator(), 0});
  for (auto _ : state) benchmark::DoNotOptimize(&buffer.take_from_rt());
}

// The learner's side of a checkpoint: the copy into the saver's triple buffer and its exchange,
// the saver thread taking and saving snapshots meanwhile (every 10 ms, to a temporary file).
void BM_CheckpointOffer(benchmark::State& state) {
  const fuzzy::RuleBase& rules = compensator();
  std::string dir = (std::filesystem::temp_directory_path() / "ehlc-bench-XXXXXX").string();
  if (::mkdtemp(dir.data()) == nullptr) {
    state.SkipWithError("no temporary directory");
    return;
  }
  io::CheckpointOptions o;
  o.path = std::filesystem::path(dir) / "bench.ehlc";
  o.every_s = 0.01;
  {
    io::CheckpointSaver saver(o, "bench", rules, 0, -1);
    std::uint64_t v = 0;
    for (auto _ : state) {
      ++v;
      saver.offer_from_learner({v, v, true}, rules);
    }
    (void)saver.finish();
  }
  std::filesystem::remove_all(dir);
}

BENCHMARK(BM_ControlTick)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_ControlTickDirect)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_ControlTickWithPressure)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_TickPartSetpoint)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_TickPartFrame)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_TickPartInference)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_TickPartLaw)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_TickPartCommand)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_TickPartRecord)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_SnapshotPublish)->Unit(benchmark::kMicrosecond)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_SnapshotCopyFloor)->Unit(benchmark::kMicrosecond)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_SnapshotTake)->Repetitions(7)->ReportAggregatesOnly(true);
BENCHMARK(BM_CheckpointOffer)->Unit(benchmark::kMicrosecond)->Repetitions(7)->ReportAggregatesOnly(true);

}  // namespace

int main(int argc, char** argv) {
  ehlc::bench::MedianReporter reporter;
  if (!ehlc::bench::run_benchmarks(argc, argv, reporter)) return 1;
  auto get = [&](const char* name) { return reporter.median_ns(name); };
  std::printf("figure control_tick_median %.1f ns\n", get("BM_ControlTick"));
  std::printf("figure control_tick_direct_median %.1f ns\n", get("BM_ControlTickDirect"));
  std::printf("figure control_tick_pl_median %.1f ns\n", get("BM_ControlTickWithPressure"));
  // The tick by its parts (snapshot take included), and their sum beside the whole.
  double parts = get("BM_SnapshotTake");
  for (const auto& [name, figure] : std::initializer_list<std::pair<const char*, const char*>>{
           {"BM_TickPartSetpoint", "tick_part_setpoint_median"},
           {"BM_TickPartFrame", "tick_part_frame_median"},
           {"BM_TickPartInference", "tick_part_inference_median"},
           {"BM_TickPartLaw", "tick_part_law_median"},
           {"BM_TickPartCommand", "tick_part_command_median"},
           {"BM_TickPartRecord", "tick_part_record_median"}}) {
    parts += get(name);
    std::printf("figure %s %.1f ns\n", figure, get(name));
  }
  std::printf("figure tick_parts_sum_median %.1f ns\n", parts);
  std::printf("figure snapshot_publish_median %.0f ns\n", get("BM_SnapshotPublish"));
  std::printf("figure snapshot_copy_floor_median %.0f ns\n", get("BM_SnapshotCopyFloor"));
  std::printf("figure snapshot_take_median %.2f ns\n", get("BM_SnapshotTake"));
  std::printf("figure checkpoint_offer_median %.0f ns\n", get("BM_CheckpointOffer"));
  namespace b = ehlc::bench::baseline;
  b::print_speedup("control_tick", b::kControlTickNs, get("BM_ControlTick"));
  b::print_speedup("control_tick_direct", b::kControlTickDirectNs, get("BM_ControlTickDirect"));
  b::print_speedup("control_tick_pl", b::kControlTickPlNs, get("BM_ControlTickWithPressure"));
  b::print_speedup("snapshot_publish", b::kSnapshotPublishNs, get("BM_SnapshotPublish"));
  return 0;
}
