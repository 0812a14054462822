// The runtime instantiated once, in compensation_runtime.cpp, for the paper's
// controllers (control::CompensationLaw): every caller of rt::run with that law shares it.
#pragma once

#include "ehlc/control/compensation.h"
#include "ehlc/io/files/records.h"
#include "ehlc/rt/runtime.h"

namespace ehlc::rt {

extern template RunResult<fuzzy::RuleBase> run<control::CompensationLaw>(
    PlantIo&, SetpointSource&, const control::CompensationLaw&, const fuzzy::RuleBase&, const RuntimeConfig&,
    const RecordSink<control::CompensationSample>&);
extern template RunResult<fuzzy::RuleBase> run<control::CompensationLaw>(
    PlantIo&, SetpointSource&, const control::CompensationLaw&, const fuzzy::RuleBase&, const RuntimeConfig&,
    const RunObservers<control::CompensationSample, fuzzy::RuleBase>&, AxisControl*);

}  // namespace ehlc::rt
