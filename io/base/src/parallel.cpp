#include "ehlc/io/base/parallel.h"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace ehlc::io {

unsigned jobs_for(unsigned requested, std::size_t items) noexcept {
  const unsigned cores = std::max(1U, std::thread::hardware_concurrency());
  const std::size_t jobs = std::min<std::size_t>(requested > 0 ? requested : cores, std::max<std::size_t>(items, 1));
  return static_cast<unsigned>(jobs);
}

void run_in_order(std::size_t n, unsigned jobs, const std::function<void(std::size_t)>& work,
                  const std::function<void(std::size_t)>& taken) {
  struct Item {
    std::exception_ptr error;
    bool ended = false;
  };
  std::vector<Item> items(n);
  std::mutex m;
  std::condition_variable ended;
  std::size_t next = 0;
  bool stopped = false;  // no item starts any more
  const auto worker = [&] {
    for (;;) {
      std::size_t i = 0;
      {
        const std::lock_guard<std::mutex> lock(m);
        if (stopped || next == n) return;
        i = next++;
      }
      std::exception_ptr error;
      try {
        work(i);
      } catch (...) {
        error = std::current_exception();
      }
      {
        const std::lock_guard<std::mutex> lock(m);
        stopped = stopped || error != nullptr;
        items[i] = {error, true};
      }
      ended.notify_all();
    }
  };
  std::vector<std::thread> threads;
  const auto stop_and_join = [&] {
    {
      const std::lock_guard<std::mutex> lock(m);
      stopped = true;
    }
    for (std::thread& t : threads) t.join();
    threads.clear();
  };
  struct Joiner {  // however this is left, every thread is joined
    const decltype(stop_and_join)& join;
    ~Joiner() { join(); }
  } joiner{stop_and_join};
  for (unsigned j = 0; j < std::max(1U, jobs); ++j) threads.emplace_back(worker);
  for (std::size_t i = 0; i < n; ++i) {
    std::exception_ptr error;
    {
      std::unique_lock<std::mutex> lock(m);
      // An item not started once the others have stopped cannot come: the error that stopped
      // them is at a lower index, and was thrown there.
      ended.wait(lock, [&] { return items[i].ended || (stopped && i >= next); });
      if (!items[i].ended) throw std::logic_error("run_in_order: item " + std::to_string(i) + " never ran");
      error = items[i].error;
    }
    if (error) {
      stop_and_join();
      taken(i);
      std::rethrow_exception(error);
    }
    taken(i);
  }
}

}  // namespace ehlc::io
