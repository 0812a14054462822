#include "ehlc/io/experiments/sweep.h"

#include <toml++/toml.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "ehlc/io/base/config.h"
#include "ehlc/io/base/output_dir.h"
#include "ehlc/io/base/parallel.h"
#include "ehlc/io/base/plot_script.h"
#include "ehlc/io/base/process.h"
#include "ehlc/io/base/text_file.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/experiments/scenario_parts.h"
#include "ehlc/io/files/names.h"

namespace ehlc::io {
namespace {

using json = nlohmann::json;
using Shape = control::Reference::Shape;

// The three runs of every point: the project's default, the paper's compensator inputs, and the
// default without learning.
constexpr const char* kDefaultRun = "default";
constexpr const char* kPaperRun = "paper-inputs";
constexpr const char* kNoLearningRun = "no-learning";

struct Point {
  std::size_t index = 0;
  double load_kg = 0.0;
  double accumulator_bar = 0.0;
  double temperature_c = 0.0;
  Shape reference = Shape::kSine;
  double amplitude_mm = 0.0;
  double frequency_hz = 0.0;

  [[nodiscard]] std::string name() const {
    char buf[16];
    (void)std::snprintf(buf, sizeof buf, "p%03zu", index);
    return buf;
  }
};

std::vector<Point> points_of(const SweepGrid& g) {
  std::vector<Point> points;
  for (const Shape r : g.references) {
    for (const double a : g.amplitude_mm) {
      for (const double f : g.frequency_hz) {
        for (const double t : g.temperature_c) {
          for (const double p : g.accumulator_bar) {
            for (const double l : g.load_kg) points.push_back({points.size(), l, p, t, r, a, f});
          }
        }
      }
    }
  }
  return points;
}

void check_axis(const std::vector<double>& v, const char* name, double lo, double hi) {
  if (v.empty()) throw ConfigError(std::string("sweep: the axis ") + name + " has no value");
  for (const double x : v) {
    if (!std::isfinite(x) || x < lo || x > hi) {
      std::ostringstream s;
      s << "sweep: " << name << " = " << x << " is not a finite number in [" << lo << ", " << hi << "]";
      throw ConfigError(s.str());
    }
  }
}

// The point's scenario: the base's [scenario] and [training], its [control] with the point's
// plant and reference on the single-thread runtime, and the three runs.
std::string point_scenario(const toml::table& base, const Point& p) {
  toml::table doc = base;
  doc.erase("variant");
  toml::table* scenario = doc["scenario"].as_table();
  scenario->insert_or_assign("name", "sweep-" + p.name());
  toml::table* control = doc["control"].as_table();
  const toml::table* old_reference = (*control)["reference"].as_table();
  const double centre = old_reference != nullptr ? (*old_reference)["centre_m"].value_or(0.125) : 0.125;
  control->insert_or_assign("reference", toml::table{{"shape", p.reference == Shape::kSine ? "sine" : "triangle"},
                                                     {"centre_m", centre},
                                                     {"amplitude_m", p.amplitude_mm * 1e-3},
                                                     {"frequency_hz", p.frequency_hz}});
  control->insert_or_assign("runtime", "single-thread");
  control->insert_or_assign("load_mass_kg", p.load_kg);
  control->insert_or_assign("accumulator_pa", p.accumulator_bar * 1e5);
  control->insert_or_assign("oil_temperature_c", p.temperature_c);
  control->erase("target");
  control->erase("figure");
  toml::array variants;
  variants.push_back(toml::table{{"name", kDefaultRun}});
  variants.push_back(toml::table{{"name", kPaperRun}, {"anticipation", "none"}});
  variants.push_back(toml::table{{"name", kNoLearningRun}, {"learning", "off"}});
  doc.insert_or_assign("variant", std::move(variants));
  std::ostringstream s;
  s << "# ehlc sweep, point " << p.name() << "\n" << doc << "\n";
  return s.str();
}

struct Outcome {
  double error = 0.0;  ///< steady RMS error, % of the amplitude
  bool unstable = false;
  bool saturated = false;
};

std::map<std::string, Outcome> outcomes(const std::filesystem::path& metrics) {
  std::ifstream in(metrics);
  const json j = json::parse(in);
  std::map<std::string, Outcome> by_run;
  for (const json& r : j.at("runs")) {
    by_run[r.at("name").get<std::string>()] = {r.at("rms_error_last_periods_percent").get<double>(),
                                               r.at("unstable").get<bool>(), r.at("saturated").get<bool>()};
  }
  return by_run;
}

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

struct Row {
  Point point;
  Outcome with;   // the default
  Outcome paper;  // the paper's inputs
  Outcome off;    // no learning
  [[nodiscard]] double gain() const { return with.error > 0.0 ? off.error / with.error : 0.0; }
};

const char* shape_text(Shape s) { return s == Shape::kSine ? "sine" : "triangle"; }

void write_csv(const std::filesystem::path& path, const std::vector<Row>& rows) {
  write_file_atomically(path, [&rows](std::ostream& o) {
    o << "point,load_kg,accumulator_bar,temperature_c,reference,amplitude_mm,frequency_hz,error_percent,"
         "error_paper_inputs_percent,error_no_learning_percent,learning_gain,unstable,unstable_paper_inputs,"
         "saturated,saturated_paper_inputs\n";
    for (const Row& r : rows) {
      const Point& p = r.point;
      o << p.name() << "," << p.load_kg << "," << p.accumulator_bar << "," << p.temperature_c << ","
        << shape_text(p.reference) << "," << p.amplitude_mm << "," << p.frequency_hz << "," << fixed(r.with.error, 4)
        << "," << fixed(r.paper.error, 4) << "," << fixed(r.off.error, 4) << "," << fixed(r.gain(), 3) << ","
        << (r.with.unstable ? 1 : 0) << "," << (r.paper.unstable ? 1 : 0) << "," << (r.with.saturated ? 1 : 0) << ","
        << (r.paper.saturated ? 1 : 0) << "\n";
    }
  });
}

std::string flags(const Outcome& o) {
  return std::string(o.unstable ? " (unstable)" : "") + (o.saturated ? " (saturated)" : "");
}

void write_markdown(const std::filesystem::path& path, const std::vector<Row>& rows, const std::string& base,
                    double seconds) {
  write_file_atomically(path, [&](std::ostream& o) {
    o << "# ehlc sweep of " << base << "\n\n"
      << rows.size() << " operating points, each three single-thread runs: the project's default (anticipation, "
      << "learning by feedback error), the paper's compensator inputs h*(y_ref, v, y) (learning by the recency mean), "
      << "and the default without learning. Steady RMS error in % of "
      << "the amplitude over the last three reference periods; the learning gain is the error without learning "
      << "over the error with it. " << fixed(seconds, 1) << " s.\n\n"
      << "| Point | Load | Accumulator | Oil | Reference | Default | Paper's h* | No learning | Learning gain |\n"
      << "|---|---|---|---|---|---|---|---|---|\n";
    for (const Row& r : rows) {
      const Point& p = r.point;
      o << "| " << p.name() << " | " << p.load_kg << " kg | " << p.accumulator_bar << " bar | " << p.temperature_c
        << " C | " << shape_text(p.reference) << " " << p.amplitude_mm << " mm " << p.frequency_hz << " Hz | "
        << fixed(r.with.error, 2) << " %" << flags(r.with) << " | " << fixed(r.paper.error, 2) << " %" << flags(r.paper)
        << " | " << fixed(r.off.error, 2) << " %" << flags(r.off) << " | " << fixed(r.gain(), 1) << "x |\n";
    }
  });
}

// The base must be a control scenario with a training stage and a controller.
void check_base(const ScenarioDocument& base) {
  const ConfigTable root(base.table, base.source, "");
  if (root.table("scenario").text_or("kind", "") != "control" || !base.table.contains("training") ||
      !base.table.contains("control")) {
    throw ConfigError(base.source + ": a sweep's base is a control scenario with [training] and [control]");
  }
}

// Every point, `jobs` at a time on threads of their own (parallel.h), "point" printed for each
// in order; a point that fails ends the sweep, naming it, with the end of its log. Every point
// trains as the base does ([training] and [plant] are the base's; the point's plant is its
// [control]'s): one training record for them all, made by the first, which the others wait
// for. (Each point was an `ehlc run` of its own before, and made the record again: two thirds
// of the default sweep's simulated time.)
void run_points(const std::vector<Point>& points, const std::filesystem::path& at, unsigned jobs, std::ostream& out) {
  TrainingRecordCache records;
  run_in_order(
      points.size(), jobs,
      [&](std::size_t i) {
        const Point& p = points[i];
        const ScenarioDocument doc = load_scenario(at / (p.name() + ".toml"));
        const ConfigTable root(doc.table, doc.source, "");
        ExperimentOptions e;
        e.out_dir = at / p.name();
        e.plots = false;
        e.progress = false;
        e.training_records = &records;
        e.training_key = training_key(doc.table, e.time_scale);
        const std::filesystem::path log_file = at / (p.name() + ".log");
        std::ostringstream log;
        try {
          (void)run_experiment(root, read_meta(root, doc.base_dir), e, log);
        } catch (const std::exception& error) {
          write_text_file_atomically(log_file, log.str());
          std::string tail;
          for (const std::string& line : last_lines(log_file, 8)) tail += "  " + line + "\n";
          throw std::runtime_error("sweep: point " + p.name() + " failed (" + error.what() +
                                   "); the end of its log:\n" + tail);
        }
        write_text_file_atomically(log_file, log.str());
      },
      [&](std::size_t i) {
        const Point& p = points[i];
        out << "point     " << p.name() << ": " << p.load_kg << " kg, " << p.accumulator_bar << " bar, "
            << p.temperature_c << " C, " << shape_text(p.reference) << " " << p.amplitude_mm << " mm at "
            << p.frequency_hz << " Hz\n"
            << std::flush;
      });
}

void report(const std::vector<Row>& rows, double seconds, const SweepOptions& o, std::ostream& out) {
  std::size_t unstable = 0;
  std::size_t within = 0;
  double worst = 0.0;
  for (const Row& r : rows) {
    unstable += r.with.unstable ? 1U : 0U;
    within += r.with.error <= 2.0 ? 1U : 0U;
    worst = std::max(worst, r.with.error);
  }
  out << "sweep     " << rows.size() << " points in " << fixed(seconds, 1) << " s: " << within
      << " within 2 % with the default (the worst " << fixed(worst, 2) << " %), " << unstable << " unstable\n"
      << "wrote     " << (o.out_dir / "sweep.csv").string() << ", " << (o.out_dir / "sweep.md").string()
      << (o.plots ? ", " + (o.out_dir / "heatmap.png").string() : std::string()) << "\n";
}

}  // namespace

SweepGrid read_sweep_grid(const std::filesystem::path& file, SweepGrid grid) {
  const ScenarioDocument doc = load_scenario(file);
  const ConfigTable root(doc.table, doc.source, "");
  const ConfigTable t = root.table("sweep");
  const auto numbers = [&t](const char* key, std::vector<double>& v, double lo, double hi) {
    if (t.has(key)) v = t.numbers(key, lo, hi);
  };
  numbers("load_kg", grid.load_kg, 0.0, 10000.0);
  numbers("accumulator_bar", grid.accumulator_bar, 1.0, 1000.0);
  numbers("temperature_c", grid.temperature_c, -20.0, 100.0);
  numbers("amplitude_mm", grid.amplitude_mm, 0.1, 250.0);
  numbers("frequency_hz", grid.frequency_hz, 1e-3, 10.0);
  if (t.has("reference")) grid.references = t.choices("reference", kWaveShapeNames);
  t.reject_unknown_keys();
  root.reject_unknown_keys();
  return grid;
}

void check_sweep_grid(const SweepGrid& g) {
  check_axis(g.load_kg, "load_kg", 0.0, 10000.0);
  check_axis(g.accumulator_bar, "accumulator_bar", 1.0, 1000.0);
  check_axis(g.temperature_c, "temperature_c", -20.0, 100.0);
  check_axis(g.amplitude_mm, "amplitude_mm", 0.1, 250.0);
  check_axis(g.frequency_hz, "frequency_hz", 1e-3, 10.0);
  if (g.references.empty()) throw ConfigError("sweep: the axis reference has no value");
  if (g.points() > kMaxSweepPoints) {
    throw ConfigError("sweep: the grid has " + std::to_string(g.points()) + " points; at most " +
                      std::to_string(kMaxSweepPoints) + " are allowed");
  }
}

void run_sweep(const SweepOptions& o, std::ostream& out) {
  check_sweep_grid(o.grid);
  const ScenarioDocument base = load_scenario(o.scenario);
  check_base(base);
  const std::vector<Point> points = points_of(o.grid);
  // Every point's scenario made before the first runs.
  std::vector<std::string> texts;
  texts.reserve(points.size());
  for (const Point& p : points) texts.push_back(point_scenario(base.table, p));
  OutputDir dir(o.out_dir, "ehlc sweep");
  const std::filesystem::path at = dir.staging() / "points";
  std::filesystem::create_directories(at);
  for (std::size_t i = 0; i < points.size(); ++i)
    write_text_file_atomically(at / (points[i].name() + ".toml"), texts[i]);
  const unsigned jobs = jobs_for(o.jobs, points.size());
  out << "sweep     " << points.size() << " points of " << base.source << " (3 runs each), " << jobs << " at a time\n";
  const auto start = std::chrono::steady_clock::now();
  run_points(points, at, jobs, out);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<Row> rows;
  for (const Point& p : points) {
    const auto by_run = outcomes(at / p.name() / "metrics.json");
    rows.push_back({p, by_run.at(kDefaultRun), by_run.at(kPaperRun), by_run.at(kNoLearningRun)});
  }
  write_csv(dir.staging() / "sweep.csv", rows);
  write_markdown(dir.staging() / "sweep.md", rows, base.source, seconds);
  if (o.plots) run_plot_script(o.plot_dir / "sweep_heatmap.py", dir.staging() / "sweep.csv");
  dir.commit();
  report(rows, seconds, o, out);
}

}  // namespace ehlc::io
