// The sensor-frame fuzzer (frame_fuzz.h) as a seeded test: runs of seeds S, S+1, ... until
// --frames frames have been served, each run checked tick by tick; prints the figures. A
// failure prints the run's seed and tick, and the command that runs that run alone. Files on the
// command line are run as libFuzzer inputs instead (a crash file of ehlc_frame_fuzz replays here).
//
// Usage: ehlc_frame_fuzz_seeded [--frames N] [--seed S] [--runs R] [--max-ticks T] [--verbose] [FILE...]
//        (--verbose: a line per run)
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "frame_fuzz.h"

namespace {

using ehlc::fuzz::Figures;
using ehlc::fuzz::RunOutcome;

void print_failure(const RunOutcome& o, const std::string& origin, const std::string& again) {
  const ehlc::fuzz::RunSetup& s = o.setup;
  std::fprintf(stderr,
               "frame fuzz FAILED: %s, tick %llu: %s\n"
               "  run: %s, %s bound, %.0f kg, %llu ticks, batch %u, lag %u, %u hostile per 10^4 in bursts of up "
               "to %u\n"
               "  again: %s\n",
               origin.c_str(), static_cast<unsigned long long>(o.failure_tick), o.failure.c_str(),
               ehlc::fuzz::law_kind_name(s.law), s.tight_bound ? "a tight" : "the default", s.load_kg,
               static_cast<unsigned long long>(s.ticks), s.batch, s.lag, s.hostile, s.burst_max, again.c_str());
}

void print_figures(const Figures& f, double seconds) {
  std::printf("frame fuzz: %llu runs, %llu frames in %.2f s (%.2f us a frame)\n",
              static_cast<unsigned long long>(f.runs), static_cast<unsigned long long>(f.frames), seconds,
              f.frames > 0 ? seconds * 1e6 / static_cast<double>(f.frames) : 0.0);
  std::printf("  frames: %llu hostile (%llu of them valid and used), %llu missing, %llu refused\n",
              static_cast<unsigned long long>(f.frames_hostile), static_cast<unsigned long long>(f.hostile_valid),
              static_cast<unsigned long long>(f.frames_missing), static_cast<unsigned long long>(f.frames_refused));
  std::printf(
      "  commands checked: %llu (%llu at the limit); snapshots checked: %llu (%llu after a refused batch), "
      "%llu learnt consequents\n",
      static_cast<unsigned long long>(f.commands), static_cast<unsigned long long>(f.commands_limit_hit),
      static_cast<unsigned long long>(f.snapshots), static_cast<unsigned long long>(f.snapshots_refused),
      static_cast<unsigned long long>(f.rules_checked));
  std::printf("  non-finite: %llu, out of limit or bound: %llu\n", static_cast<unsigned long long>(f.non_finite),
              static_cast<unsigned long long>(f.out_of_limit));
  std::printf("  stops:");
  for (std::size_t c = 0; c < f.stops.size(); ++c) {
    if (f.stops[c] > 0) {
      std::printf(" %s %llu;", ehlc::rt::stop_cause_name(static_cast<ehlc::rt::StopCause>(c)),
                  static_cast<unsigned long long>(f.stops[c]));
    }
  }
  std::printf("\n  trips:");
  for (std::size_t c = 0; c < f.trips.size(); ++c) {
    if (f.trips[c] > 0) {
      std::printf(" %s %llu;", ehlc::rt::stop_cause_name(static_cast<ehlc::rt::StopCause>(c)),
                  static_cast<unsigned long long>(f.trips[c]));
    }
  }
  std::printf("\n  laws:");
  for (std::size_t k = 0; k < f.law_runs.size(); ++k) {
    std::printf(" %s %llu;", ehlc::fuzz::law_kind_name(static_cast<ehlc::fuzz::LawKind>(k)),
                static_cast<unsigned long long>(f.law_runs[k]));
  }
  std::printf("\n");
}

void print_run(std::uint64_t seed, const RunOutcome& o) {
  const ehlc::fuzz::RunSetup& s = o.setup;
  const Figures& f = o.figures;
  std::size_t cause = 0;
  while (cause + 1 < f.stops.size() && f.stops[cause] == 0) ++cause;
  std::printf(
      "seed %llu: %-26s %s bound, %2.0f kg, A %.3f m, f %.3f Hz, %4llu ticks, B %3u, L %3u, hostile %4u/10^4 "
      "x%u: %5llu frames, %5llu at the limit, %3llu snapshots; %s\n",
      static_cast<unsigned long long>(seed), ehlc::fuzz::law_kind_name(s.law), s.tight_bound ? "tight" : "wide ",
      s.load_kg, s.amplitude_m, s.frequency_hz, static_cast<unsigned long long>(s.ticks), s.batch, s.lag, s.hostile,
      s.burst_max, static_cast<unsigned long long>(f.frames), static_cast<unsigned long long>(f.commands_limit_hit),
      static_cast<unsigned long long>(f.snapshots), ehlc::rt::stop_cause_name(static_cast<ehlc::rt::StopCause>(cause)));
}

bool parse_count(const char* text, std::uint64_t& out) {
  char* end = nullptr;
  const unsigned long long v = std::strtoull(text, &end, 10);
  if (end == text || *end != '\0') return false;
  out = v;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t frames = 1'000'000;
  std::uint64_t seed = 1;
  std::uint64_t runs = 0;  // 0: as many as the frames take
  std::uint64_t max_ticks = 6000;
  bool verbose = false;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    std::uint64_t* target = nullptr;
    if (std::strcmp(argv[i], "--verbose") == 0) {
      verbose = true;
      continue;
    }
    if (std::strcmp(argv[i], "--frames") == 0) target = &frames;
    if (std::strcmp(argv[i], "--seed") == 0) target = &seed;
    if (std::strcmp(argv[i], "--runs") == 0) target = &runs;
    if (std::strcmp(argv[i], "--max-ticks") == 0) target = &max_ticks;
    if (target == nullptr && argv[i][0] != '-') {
      files.emplace_back(argv[i]);
      continue;
    }
    if (target == nullptr || !has_value || !parse_count(argv[i + 1], *target) ||
        (target == &max_ticks && *target < 2)) {
      std::fprintf(stderr, "usage: %s [--frames N] [--seed S] [--runs R] [--max-ticks T>=2] [FILE...]\n", argv[0]);
      return 2;
    }
    ++i;
  }
  Figures total;
  const auto start = std::chrono::steady_clock::now();
  for (const std::string& path : files) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "cannot read %s\n", path.c_str());
      return 2;
    }
    const std::vector<std::uint8_t> bytes(std::istreambuf_iterator<char>(in), {});
    ehlc::fuzz::Choices choices(bytes);
    const RunOutcome o = ehlc::fuzz::fuzz_run(choices, ehlc::fuzz::kFuzzerMaxTicks);
    total.add(o.figures);
    if (!o.failure.empty()) {
      print_failure(o, "input " + path, std::string(argv[0]) + " " + path);
      return 1;
    }
  }
  for (std::uint64_t k = 0; files.empty() && (runs > 0 ? k < runs : total.frames < frames); ++k) {
    const std::uint64_t run_seed = seed + k;
    ehlc::fuzz::Choices choices(run_seed);
    const RunOutcome o = ehlc::fuzz::fuzz_run(choices, max_ticks);
    total.add(o.figures);
    if (verbose) print_run(run_seed, o);
    if (!o.failure.empty()) {
      print_failure(o, "seed " + std::to_string(run_seed),
                    std::string(argv[0]) + " --seed " + std::to_string(run_seed) + " --runs 1 --max-ticks " +
                        std::to_string(max_ticks));
      print_figures(total, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
      return 1;
    }
  }
  print_figures(total, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  if (total.non_finite != 0 || total.out_of_limit != 0) return 1;
  return 0;
}
