// describe_model_file and export_model_fll (`ehlc model info`, `ehlc model export-fll`).
#include "ehlc/io/model_file.h"

#include <algorithm>
#include <iomanip>
#include <ostream>
#include <stdexcept>

#include "ehlc/fuzzy/persistence.h"
#include "ehlc/io/text_file.h"

namespace ehlc::io {
namespace {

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

void describe_model_file(const std::filesystem::path& path, std::ostream& out) {
  const fuzzy::RuleBase rb = fuzzy::load_rule_base(path);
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
  const fuzzy::RuleBase rb = fuzzy::load_rule_base(path);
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
