// The one instantiation of rt::run for control::CompensationLaw (compensation_runtime.h).
#include "ehlc/io/rig/compensation_runtime.h"

namespace ehlc::rt {

template RunResult<fuzzy::RuleBase> run<control::CompensationLaw>(PlantIo&, SetpointSource&,
                                                                  const control::CompensationLaw&,
                                                                  const fuzzy::RuleBase&, const RuntimeConfig&,
                                                                  const RecordSink<control::CompensationSample>&);
template RunResult<fuzzy::RuleBase> run<control::CompensationLaw>(
    PlantIo&, SetpointSource&, const control::CompensationLaw&, const fuzzy::RuleBase&, const RuntimeConfig&,
    const RunObservers<control::CompensationSample, fuzzy::RuleBase>&, AxisControl*);

}  // namespace ehlc::rt
