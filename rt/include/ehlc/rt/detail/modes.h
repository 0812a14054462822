// Internal to the runtime: run() (runtime.h), dispatched to its four modes:
//   kSingleThread  single_thread_run.h, the reference execution
//   kSerialCycle   serial_cycle_run.h, the paper's serial cycle
//   kLockstep, kRealtime  threaded_run.h, two threads (three with a sink)
// and the pieces they share in run_common.h.
#pragma once

#include <stdexcept>

#include "ehlc/control/law.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/serial_cycle_run.h"
#include "ehlc/rt/detail/single_thread_run.h"
#include "ehlc/rt/detail/threaded_run.h"
#include "ehlc/rt/result.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt {

template <control::ControlLaw Law>
RunResult<typename Law::Model> run(PlantIo& plant, SetpointSource& setpoints, const Law& law,
                                   const typename Law::Model& initial, const RuntimeConfig& config,
                                   const RunObservers<typename Law::Sample, typename Law::Model>& observers,
                                   AxisControl* control) {
  validate(config);
  law.check(initial);
  switch (config.loop.mode) {
    case Mode::kSingleThread: return detail::run_single(plant, setpoints, law, initial, config, observers, control);
    case Mode::kSerialCycle:
      return detail::SerialCycleRun<Law>(plant, setpoints, law, initial, config, control).run(observers);
    case Mode::kLockstep:
    case Mode::kRealtime:
      return detail::ThreadedRun<Law>(plant, setpoints, law, initial, config, observers, control).run();
  }
  throw std::invalid_argument("unknown runtime mode");
}

template <control::ControlLaw Law>
RunResult<typename Law::Model> run(PlantIo& plant, SetpointSource& setpoints, const Law& law,
                                   const typename Law::Model& initial, const RuntimeConfig& config,
                                   const RecordSink<typename Law::Sample>& sink) {
  return run(plant, setpoints, law, initial, config,
             RunObservers<typename Law::Sample, typename Law::Model>{sink, {}, {}, {}, {}}, nullptr);
}

}  // namespace ehlc::rt
