// The runtime instantiated once, in io/src/compensation_runtime.cpp, for the paper's
// controllers (control::CompensationLaw): every caller of rt::run with that law shares it.
#pragma once

#include "ehlc/control/compensation.h"
#include "ehlc/rt/runtime.h"

namespace ehlc::rt {

extern template RunResult<fuzzy::RuleBase> run<control::CompensationLaw>(
    PlantIo&, SetpointSource&, const control::CompensationLaw&, const fuzzy::RuleBase&, const RuntimeConfig&,
    const RecordSink<control::CompensationSample>&);
extern template RunResult<fuzzy::RuleBase> run<control::CompensationLaw>(
    PlantIo&, SetpointSource&, const control::CompensationLaw&, const fuzzy::RuleBase&, const RuntimeConfig&,
    const RunObservers<control::CompensationSample, fuzzy::RuleBase>&, AxisControl*);

}  // namespace ehlc::rt

namespace ehlc::io {

/// A tick of the paper's controllers, as telemetry and the metrics see it.
using CompensationRecord = rt::TickRecord<control::CompensationSample>;
using CompensationResult = rt::RunResult<fuzzy::RuleBase>;

}  // namespace ehlc::io
