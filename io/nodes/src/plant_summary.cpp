// The plant node's summaries (plant_node_impl.h): each run's, and the node's at its end.
#include "plant_node_impl.h"

#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>

#include "ehlc/io/base/text_file.h"

namespace ehlc::io::plant_node {

void Node::report_run(const std::string& name, const plant::Actuator& a) {
  out_ << "plant     run '" << name << "': " << steps_ << " steps, " << commands_ << " commands (" << sequence_.lost()
       << " lost by sequence number; " << passed_over_ << " passed over for a newer one";
  if (const std::uint64_t odd = sequence_.backwards() + sequence_.ahead(); odd > 0)
    out_ << "; " << odd << " out of sequence refused";
  if (sequence_.earlier_run() > 0) out_ << "; " << sequence_.earlier_run() << " of its earlier run dropped";
  if (guard_.not_finite() + guard_.out_of_range() > 0)
    out_ << "; " << guard_.not_finite() << " not finite, " << guard_.out_of_range() << " out of range";
  out_ << "), " << watchdog_trips_ << " watchdog holds";
  if (hold_.active() && watchdog_trips_ == 0) out_ << ", drive held (" << hold_.cause() << ")";
  if (writers_.foreign_writers() > 0) out_ << ", " << writers_.foreign_writers() << " other command writers rejected";
  if (published_again_ > 0) out_ << ", " << published_again_ << " states written again (unanswered for 100 ms)";
  out_ << "\n";
  {
    std::ostringstream range;  // the drive's own measurement: where the piston went, whatever the network said
    range << std::fixed << std::setprecision(3) << "plant     run '" << name << "': the piston between " << low_m_ * 1e3
          << " and " << high_m_ * 1e3 << " mm (the drive's window " << limits_.position_min_m * 1e3 << "-"
          << limits_.position_max_m * 1e3 << " mm)\n";
    out_ << range.str();
  }
  if (hold_.active()) {
    const std::string line =
        hold_.describe(a.state()[plant::Actuator::kX], a.time_s(), a.holding_valve_closed(), limits_);
    out_ << "plant     " << line << "\n";
    ep_.events.write(ehlc_EVENT_WARNING, run_index_, line);
  }
  if (o_.timing == LinkTiming::kRealtime && gaps_[0].ns > 0) {
    // Where the longest waits for a command went, on the controller's clock alone: commands
    // written on time and held back on the way follow the last before by a period; written
    // late, by the gap.
    std::ostringstream line;
    line << std::fixed << std::setprecision(3) << "plant     longest gaps between commands:";
    for (const Gap& g : gaps_) {
      if (g.ns == 0) break;
      line << (&g == gaps_.data() ? " " : ", ") << static_cast<double>(g.ns) * 1e-6 << " ms at " << g.at_s << " s ("
           << g.count << " commands to sequence " << g.sequence << ", the first written "
           << static_cast<double>(g.written_after_ns) * 1e-6 << " ms after the last before, over "
           << static_cast<double>(g.written_over_ns) * 1e-6 << " ms)";
    }
    out_ << line.str() << "\n";
  }
}

int Node::finish(int status) {
  if (!o_.latency_out.empty()) {
    const rt::LatencyHistogram& h = round_trips_->histogram();
    const rt::LatencyHistogram& w = round_trips_->loop_wake();
    std::ostringstream j;
    j << "{\"count\": " << h.count() << ", \"p50_ns\": " << h.quantile_ns(0.5)
      << ", \"p99_ns\": " << h.quantile_ns(0.99) << ", \"p999_ns\": " << h.quantile_ns(0.999)
      << ", \"max_ns\": " << h.max_ns() << ", \"loop_wake_count\": " << w.count()
      << ", \"loop_wake_p50_ns\": " << w.quantile_ns(0.5) << ", \"loop_wake_p99_ns\": " << w.quantile_ns(0.99)
      << ", \"loop_wake_max_ns\": " << w.max_ns() << "}\n";
    write_text_file_atomically(o_.latency_out, j.str());
  }
  if (stop_.requested()) out_ << "plant     stopped: " << stop_.why() << "\n";
  return status;
}

}  // namespace ehlc::io::plant_node
