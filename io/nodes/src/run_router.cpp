// Sorting the samples of the controller's topics into runs (nodes/recorder.h, RunRouter): a run
// takes the samples from its start event on, until its stop event and a drain after it; a
// stream whose tick goes back has passed on to the next run.
#include "ehlc/io/nodes/recorder.h"

#include <optional>
#include <utility>
#include <vector>

namespace ehlc::io::dds {

void RunRouter::on_description(const RunInfo& d) { descriptions_[d.run_index] = d; }

const RunInfo* RunRouter::description(std::uint32_t run_index) const {
  const auto it = descriptions_.find(run_index);
  return it != descriptions_.end() ? &it->second : nullptr;
}

RunRouter::Held* RunRouter::find(std::uint64_t serial) {
  for (Held& h : runs_) {
    if (h.serial == serial) return &h;
  }
  return nullptr;
}

RunRouter::Held* RunRouter::after(std::uint64_t serial) {
  for (Held& h : runs_) {
    if (h.serial > serial) return &h;
  }
  return nullptr;
}

// A sample of tick `tick`: to the stream's run, or the next run's once the tick has gone back.
template <typename T, typename Add>
void RunRouter::route(Stream<T>& s, std::uint64_t tick, const T& sample, Add add) {
  if (s.last_tick && tick <= *s.last_tick) {
    Held* next = s.target ? after(*s.target) : nullptr;
    if (next != nullptr) {
      s.target = next->serial;
    } else {
      s.target.reset();  // the next run has not started yet: keep its samples until it does
      s.early.clear();   // (those kept so far were of a run never started here)
    }
  }
  s.last_tick = tick;
  Held* h = s.target ? find(*s.target) : nullptr;
  if (h != nullptr) {
    add(h->run, sample);
  } else {
    s.early.push_back(sample);
  }
}

// A run starts: it takes the streams no run has, and those whose run stopped without a sample
// of theirs (a stop event replayed to a recorder that joined after that run).
template <typename T, typename Add, typename Count>
void RunRouter::on_start(Stream<T>& s, Held& started, Add add, Count count) {
  if (s.target) {
    const Held* h = find(*s.target);
    if (h != nullptr && !(h->stop_at && count(h->run) == 0)) return;
    s.last_tick.reset();
  }
  s.target = started.serial;
  for (const T& sample : s.early) add(started.run, sample);
  s.early.clear();
}

// A run has been taken: its streams pass to the next run, their ticks begun afresh.
template <typename T>
void RunRouter::on_taken(Stream<T>& s, std::uint64_t serial) {
  if (!s.target || *s.target != serial) return;
  const Held* next = after(serial);
  if (next != nullptr) {
    s.target = next->serial;
  } else {
    s.target.reset();
  }
  s.last_tick.reset();
}

namespace {

void add_sample(RecordedRun& r, const CompensationRecord& s) { r.samples.push_back(s); }
void add_rule_base(RecordedRun& r, const ehlc_RuleBaseInfo& b) { r.rule_bases.push_back(b); }
void add_statistics(RecordedRun& r, const ehlc_LoopStatistics& s) { r.statistics = s; }
std::size_t samples_of(const RecordedRun& r) { return r.samples.size(); }
std::size_t rule_bases_of(const RecordedRun& r) { return r.rule_bases.size(); }
std::size_t statistics_of(const RecordedRun& r) { return r.statistics ? 1 : 0; }

}  // namespace

void RunRouter::on_event(ehlc_EventKind kind, std::uint32_t run_index, Clock::time_point now) {
  if (kind == ehlc_EVENT_START) {
    for (Held& h : runs_) {
      if (!h.stop_at) h.stop_at = now;  // the controller started another run: this one is over
    }
    Held h;
    h.run.run_index = run_index;
    if (const RunInfo* d = description(run_index)) h.run.info = *d;
    h.serial = next_serial_++;
    runs_.push_back(std::move(h));
    Held& started = runs_.back();
    on_start(telemetry_, started, add_sample, samples_of);
    on_start(rule_bases_, started, add_rule_base, rule_bases_of);
    on_start(statistics_, started, add_statistics, statistics_of);
  } else if (kind == ehlc_EVENT_STOP) {
    for (Held& h : runs_) {
      if (h.run.run_index == run_index && !h.stop_at) {
        h.stop_at = now;
        h.run.stopped = true;
      }
    }
  }
}

void RunRouter::on_telemetry(const ehlc_ControllerTelemetry& t) { route(telemetry_, t.tick, to_record(t), add_sample); }

void RunRouter::on_rule_base(const ehlc_RuleBaseInfo& r) { route(rule_bases_, r.activation_tick, r, add_rule_base); }

void RunRouter::on_statistics(const ehlc_LoopStatistics& s) { route(statistics_, s.ticks, s, add_statistics); }

std::vector<RecordedRun> RunRouter::take_if(bool all, Clock::time_point now) {
  std::vector<RecordedRun> taken;
  for (auto it = runs_.begin(); it != runs_.end();) {
    if (!all && !(it->stop_at && now - *it->stop_at >= drain_)) {
      ++it;
      continue;
    }
    if (!it->run.info) {
      if (const RunInfo* d = description(it->run.run_index)) it->run.info = *d;
    }
    const std::uint64_t serial = it->serial;
    taken.push_back(std::move(it->run));
    it = runs_.erase(it);
    on_taken(telemetry_, serial);
    on_taken(rule_bases_, serial);
    on_taken(statistics_, serial);
  }
  return taken;
}

std::vector<RecordedRun> RunRouter::take_ended(Clock::time_point now) { return take_if(false, now); }
std::vector<RecordedRun> RunRouter::take_all() { return take_if(true, Clock::now()); }

}  // namespace ehlc::io::dds
