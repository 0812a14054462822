// `ehlc doctor` (tools/doctor.h): the report of every check, in the order of docs/deploy.md
// (which says why each matters), as a table or as JSON. The checks, by family, and what they
// share are in doctor_machine.h.
#include "ehlc/io/tools/doctor.h"

#include <algorithm>
#include <iomanip>
#include <ostream>
#include <string>

#include "doctor_machine.h"

namespace ehlc::io::doctor {

std::string_view status_name(Status s) {
  switch (s) {
    case Status::kOk: return "OK";
    case Status::kWarn: return "WARN";
    case Status::kFail: return "FAIL";
  }
  return "?";
}

int Report::count(Status s) const {
  return static_cast<int>(std::count_if(items.begin(), items.end(), [s](const Item& i) { return i.status == s; }));
}

Report inspect(const std::filesystem::path& root, const Layout& layout, const ProcessFacts& facts) {
  using namespace detail;  // the checks, listed here in their order
  const Machine m = machine_of(root, layout, facts);
  using Check = Item (*)(const Machine&);
  constexpr Check kChecks[] = {check_kernel,      check_cpus,         check_isolcpus,
                               check_nohz_full,   check_rcu_nocbs,    check_governor,
                               check_cstates,     check_irqs,         check_default_irq_affinity,
                               check_rtprio,      check_memlock,      check_fifo,
                               check_affinity,    check_thp,          check_swap,
                               check_timer_slack, check_rt_throttling};
  Report r;
  for (const Check c : kChecks) r.items.push_back(c(m));
  return r;
}

void print_table(const Report& report, std::ostream& out) {
  std::size_t width = 0;
  for (const Item& i : report.items) width = std::max(width, i.name.size());
  for (const Item& i : report.items) {
    out << std::left << std::setw(5) << status_name(i.status) << " " << std::setw(static_cast<int>(width)) << i.name
        << std::right << "  " << i.found << "\n";
    if (!i.fix.empty()) out << "      fix: " << i.fix << "\n";
  }
  out << "doctor: " << report.count(Status::kOk) << " OK, " << report.count(Status::kWarn) << " WARN, "
      << report.count(Status::kFail) << " FAIL\n";
}

nlohmann::ordered_json to_json(const Report& report, const Layout& layout) {
  nlohmann::ordered_json items = nlohmann::ordered_json::array();
  for (const Item& i : report.items) {
    items.push_back(
        {{"name", i.name}, {"status", std::string(status_name(i.status))}, {"found", i.found}, {"fix", i.fix}});
  }
  return {{"fast_cpu", layout.fast_cpu},
          {"items", items},
          {"summary",
           {{"ok", report.count(Status::kOk)},
            {"warn", report.count(Status::kWarn)},
            {"fail", report.count(Status::kFail)}}}};
}

}  // namespace ehlc::io::doctor
