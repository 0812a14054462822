// describe_model_file and export_model_fll (`ehlc model info`, `ehlc model export-fll`).
#include "ehlc/io/files/model_file.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <ostream>
#include <span>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/base/config.h"
#include "ehlc/io/base/text_file.h"

namespace ehlc::io {
namespace {

// The inputs and output of each compensator, in the order the law feeds them, as the training
// stage names them (engine/training/src/training.cpp).
struct CompensatorShape {
  std::vector<std::string> inputs;
  std::string output;
};

CompensatorShape expected_shape(const control::CompensationConfig& c) {
  if (c.topology == control::Topology::kDirect) return {{"y", "omega", "v"}, "y_ref"};  // g*, eq. 5
  if (c.load_pressure_input) return {{"y_ref", "v", "y", "P_l"}, "omega"};
  return {{"y_ref", "v", "y"}, "omega"};
}

std::string listed(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return "(" + s + ")";
}

// What the rules hold: how many were interpolated, and the range of the defined consequents.
struct RuleCensus {
  std::size_t interpolated = 0;
  bool any = false;
  double lo = 0.0;
  double hi = 0.0;
};

RuleCensus census(const fuzzy::RuleBase& rb) {
  RuleCensus c;
  for (const fuzzy::Rule& r : rb.rules()) {
    if (r.is_null()) continue;
    c.interpolated += (r.flags & fuzzy::kRuleInterpolated) != 0 ? 1U : 0U;
    c.lo = c.any ? std::min(c.lo, r.consequent) : r.consequent;
    c.hi = c.any ? std::max(c.hi, r.consequent) : r.consequent;
    c.any = true;
  }
  return c;
}

}  // namespace

fuzzy::RuleBase load_model_file(const std::filesystem::path& path, const std::string& what) {
  check_regular_file(path, what, kModelFileMaxBytes);
  return fuzzy::load_rule_base(path);
}

void check_compensator_model(const control::CompensationLaw& law, const fuzzy::RuleBase& model,
                             const std::string& what) {
  const control::CompensationConfig& c = law.config();
  if (c.topology == control::Topology::kPOnly) return;
  const CompensatorShape want = expected_shape(c);
  std::vector<std::string> have;
  for (const fuzzy::Partition& p : model.inputs()) have.push_back(p.name());
  if (have != want.inputs || model.output_name() != want.output) {
    throw ConfigError(what + ": the model takes " + std::to_string(have.size()) + " inputs " + listed(have) +
                      " and concludes " + model.output_name() + "; the compensator " + law.compensator_name() +
                      " needs " + std::to_string(want.inputs.size()) + " inputs " + listed(want.inputs) +
                      " and concludes " + want.output);
  }
  const std::span<const fuzzy::Rule> rules = model.rules();
  for (std::size_t i = 0; i < rules.size(); ++i) {
    const fuzzy::Rule& r = rules[i];
    if (!r.is_null() && !(std::abs(r.consequent) <= c.consequent_bound)) {
      std::ostringstream s;
      s << what << ": rule " << i << " concludes " << r.consequent << ", outside the compensator's bound [-"
        << c.consequent_bound << ", " << c.consequent_bound
        << "] (every batch learnt from it would be refused: learning would never apply)";
      throw ConfigError(s.str());
    }
  }
}

void describe_model_file(const std::filesystem::path& path, std::ostream& out) {
  const fuzzy::RuleBase rb = load_model_file(path, "rule base");
  out << path.string() << ": rule base, format version " << fuzzy::kRuleBaseFormatVersion << "\n";
  out << "  output  " << rb.output_name() << "\n";
  for (const fuzzy::Partition& p : rb.inputs()) {
    out << "  input   " << std::left << std::setw(10) << p.name() << std::right << p.size() << " sets on [" << p.min()
        << ", " << p.max() << "]" << (p.is_uniform() ? ", evenly spaced" : "") << "\n";
  }
  const RuleCensus c = census(rb);
  const std::size_t nulls = rb.null_count();
  out << "  rules   " << rb.cell_count() << " cells: " << rb.cell_count() - nulls - c.interpolated << " learnt, "
      << c.interpolated << " interpolated, " << nulls << " null ("
      << (rb.null_policy() == fuzzy::NullPolicy::kExclude ? "left out of inference" : "concluding 0") << ")\n";
  if (c.any) out << "  range   consequents in [" << c.lo << ", " << c.hi << "]\n";
}

void export_model_fll(const std::filesystem::path& path, const std::filesystem::path& fll_path, std::ostream& out,
                      std::ostream& log) {
  const fuzzy::RuleBase rb = load_model_file(path, "rule base");
  const std::string name = path.stem().string();
  const std::string fll = fuzzy::to_fll(rb, name.empty() ? "ehlc" : name);
  if (fll_path.empty() || fll_path == "-") {
    out << fll;
    return;
  }
  write_text_file_atomically(fll_path, fll);
  log << "wrote " << fll_path.string() << "\n";
}

}  // namespace ehlc::io
