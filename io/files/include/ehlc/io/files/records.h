// A tick's record of the compensation law, as the runtime hands it to telemetry, and its run's
// result: what the metrics, the telemetry files and the recorder read.
#pragma once

#include "ehlc/control/compensation.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/rt/record.h"
#include "ehlc/rt/result.h"

namespace ehlc::io {

using CompensationRecord = rt::TickRecord<control::CompensationSample>;
using CompensationResult = rt::RunResult<fuzzy::RuleBase>;

}  // namespace ehlc::io
