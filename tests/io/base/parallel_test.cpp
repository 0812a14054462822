// Work items side by side, taken in order (io/base/parallel.h): every item taken once, in
// index order, whatever order they end in; the lowest index's error thrown after the items
// running have ended, with that item taken first and the items after it not started; the
// number of jobs bounded by the items and the cores.
#include "ehlc/io/base/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace ehlc::io {
namespace {

TEST(RunInOrder, EveryItemIsTakenOnceInIndexOrderWhateverOrderTheyEndIn) {
  for (const unsigned jobs : {1U, 2U, 3U, 8U}) {
    constexpr std::size_t kItems = 12;
    std::vector<int> done(kItems, 0);
    std::vector<std::size_t> taken;
    std::atomic<int> running{0};
    std::atomic<int> most{0};
    run_in_order(
        kItems, jobs,
        [&](std::size_t i) {
          const int now = running.fetch_add(1) + 1;
          int seen = most.load();
          while (now > seen && !most.compare_exchange_weak(seen, now)) {
          }
          // The early items take longest: they end after later ones.
          std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(kItems - i)));
          done[i] = 1;
          running.fetch_sub(1);
        },
        [&](std::size_t i) {
          EXPECT_EQ(done[i], 1) << "item " << i << " taken before it ended";
          taken.push_back(i);
        });
    ASSERT_EQ(taken.size(), kItems) << jobs << " jobs";
    for (std::size_t i = 0; i < kItems; ++i) EXPECT_EQ(taken[i], i) << jobs << " jobs";
    EXPECT_LE(most.load(), static_cast<int>(jobs));
    if (jobs > 1) {
      EXPECT_GT(most.load(), 1) << "the items never ran side by side";
    }
  }
}

TEST(RunInOrder, TheLowestIndexsErrorIsThrownOnceTheOthersHaveEnded) {
  std::vector<std::atomic<bool>> started(20);
  std::vector<std::atomic<bool>> ended(20);
  std::vector<std::size_t> taken;
  try {
    run_in_order(
        20, 2,
        [&](std::size_t i) {
          started[i] = true;
          if (i == 3) throw std::runtime_error("item 3 failed");
          if (i == 4) {  // running while 3 fails: it ends before the error is thrown
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            ended[i] = true;
            throw std::runtime_error("item 4 failed too");
          }
          ended[i] = true;
        },
        [&](std::size_t i) { taken.push_back(i); });
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "item 3 failed");
  }
  EXPECT_EQ(taken, (std::vector<std::size_t>{0, 1, 2, 3}));  // the failed one taken: what it said
  std::size_t after = 0;
  for (std::size_t i = 5; i < 20; ++i) after += started[i] ? 1U : 0U;
  EXPECT_LE(after, 1U) << "items went on starting after the error";
  if (started[4]) {
    EXPECT_TRUE(ended[4]) << "the error was thrown while item 4 still ran";
  }
}

TEST(RunInOrder, AnErrorOfTheTakerJoinsTheItemsFirst) {
  std::atomic<int> running{0};
  EXPECT_THROW(run_in_order(
                   6, 2,
                   [&](std::size_t) {
                     running.fetch_add(1);
                     std::this_thread::sleep_for(std::chrono::milliseconds(20));
                     running.fetch_sub(1);
                   },
                   [&](std::size_t i) {
                     if (i == 1) throw std::logic_error("taker");
                   }),
               std::logic_error);
  EXPECT_EQ(running.load(), 0);
}

TEST(JobsFor, OnePerCoreByDefaultAtMostTheItemsAtLeastOne) {
  const unsigned cores = std::max(1U, std::thread::hardware_concurrency());
  EXPECT_EQ(jobs_for(0, 1000), cores);
  EXPECT_EQ(jobs_for(5, 3), 3U);
  EXPECT_EQ(jobs_for(5, 0), 1U);
  EXPECT_EQ(jobs_for(1, 1000), 1U);
}

}  // namespace
}  // namespace ehlc::io
