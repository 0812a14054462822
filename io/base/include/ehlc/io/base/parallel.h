// Work items run side by side, their results taken in order: `ehlc results`' scenarios and a
// stability scenario's cases (each run is deterministic by itself, so the same output at any
// number of jobs).
#pragma once

#include <cstddef>
#include <functional>

namespace ehlc::io {

/// The number of jobs for `requested` (0: one per core), at most `items` and at least 1.
unsigned jobs_for(unsigned requested, std::size_t items) noexcept;

/// Runs `work(i)` for every i in [0, n), `jobs` at a time on threads of their own, and
/// `taken(i)` on the calling thread for each i in order, once it and every item before it have
/// ended. A `work` that throws stops the items not yet started; once the items running have
/// ended, its item is taken (what it did before it threw) and its error (the lowest index's)
/// thrown on the calling thread. `taken` may throw too; then the threads are joined first.
void run_in_order(std::size_t n, unsigned jobs, const std::function<void(std::size_t)>& work,
                  const std::function<void(std::size_t)>& taken);

}  // namespace ehlc::io
