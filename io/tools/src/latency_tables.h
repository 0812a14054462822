// Private to io/tools/src (the latency benchmark's pieces): the line each block prints as it
// ends (the tables and the figure lines are latency_bench.h's).
#pragma once

#include <cstddef>
#include <iosfwd>

#include "ehlc/io/tools/latency_bench.h"

namespace ehlc::io::latency_bench {

/// `block   1/8   1 kHz  quiet        ours     2000 wake-ups  p99 ...`, block `b` of `total` in `c`.
void print_block(const Block& b, std::size_t total, const Condition& c, std::ostream& out);

}  // namespace ehlc::io::latency_bench
