#include "io/ordered_stream.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "io/error.h"

namespace rigcal {
namespace {

struct Slot {
  int item = -1;
  long value = 0;
};

void Sleep(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }

// Items of uneven cost on two workers come out in order, each with its own result, and never more
// items in flight than slots (a slot handed to a new item before its old one was delivered would
// show as a wrong value or a count above 3).
TEST(OrderedStream, DeliversInOrderThroughReusedSlots) {
  std::vector<Slot> slots(3);
  std::vector<int> order;
  std::atomic<int> in_flight{0}, most{0};
  std::set<const Slot*> used;
  std::mutex m;
  const int failed = RunOrderedStream<Slot>(
      40, 2, &slots,
      [&](int i, Slot& s) {
        const int now = ++in_flight;
        int seen = most.load();
        while (now > seen && !most.compare_exchange_weak(seen, now)) {}
        std::lock_guard<std::mutex> lock(m);
        used.insert(&s);
        s.item = i;
      },
      [&](int i, Slot& s, int) {
        Sleep(i % 3 == 0 ? 6 : 1);  // every third item slower: later ones finish first
        s.value = static_cast<long>(s.item) * s.item;
        EXPECT_EQ(s.item, i);
      },
      [&](int i, Slot& s) {
        EXPECT_EQ(s.item, i);
        EXPECT_EQ(s.value, static_cast<long>(i) * i);
        order.push_back(i);
        --in_flight;
      },
      [&](int i, const std::string& what) { ADD_FAILURE() << i << ": " << what; });
  EXPECT_EQ(failed, 0);
  ASSERT_EQ(order.size(), 40u);
  for (int i = 0; i < 40; ++i) EXPECT_EQ(order[static_cast<size_t>(i)], i);
  EXPECT_LE(most.load(), 3);
  EXPECT_EQ(used.size(), 3u);
}

// The reader runs ahead: item 1 is read while item 0 is still being worked on.
TEST(OrderedStream, ReadsAheadOfTheWork) {
  std::atomic<bool> work0_running{false}, read1_during_work0{false};
  StreamStages st;
  st.read = [&](int i, int) {
    if (i != 1) return;
    // Item 0's work may not have begun yet; a stream that reads only between works never sees it running.
    for (int k = 0; k < 200 && !work0_running; ++k) Sleep(5);
    read1_during_work0 = work0_running.load();
  };
  st.work = [&](int i, int, int) {
    if (i != 0) return;
    work0_running = true;
    Sleep(1500);
    work0_running = false;
  };
  st.deliver = [](int, int) {};
  EXPECT_EQ(RunOrderedStream(3, 1, 3, st), 0);
  EXPECT_TRUE(read1_during_work0.load());
}

// A rigcal::Error in any stage fails that item only, with its message; the others are delivered.
TEST(OrderedStream, ItemThatFailsIsReportedAndSkipped) {
  std::vector<int> delivered;
  std::vector<std::pair<int, std::string>> failures;
  StreamStages st;
  st.read = [](int i, int) {
    if (i == 2) throw Error("frame 2.png", "cannot read image");
  };
  st.work = [](int i, int, int) {
    if (i == 5) throw Error("frame 5: too few depth pixels");
  };
  st.deliver = [&](int i, int) {
    if (i == 7) throw Error("out/7.png", "cannot write");
    delivered.push_back(i);
  };
  st.failed = [&](int i, const std::string& what) { failures.emplace_back(i, what); };
  EXPECT_EQ(RunOrderedStream(10, 2, 3, st), 3);
  EXPECT_EQ(delivered, (std::vector<int>{0, 1, 3, 4, 6, 8, 9}));
  ASSERT_EQ(failures.size(), 3u);
  EXPECT_EQ(failures[0].first, 2);
  EXPECT_NE(failures[0].second.find("frame 2.png"), std::string::npos);
  EXPECT_EQ(failures[1].first, 5);
  EXPECT_NE(failures[1].second.find("too few depth pixels"), std::string::npos);
  EXPECT_EQ(failures[2].first, 7);
}

// Any other exception ends the stream (no hang, no item after it delivered) and is rethrown.
TEST(OrderedStream, OtherExceptionStopsTheStreamAndIsRethrown) {
  std::atomic<int> delivered{0};
  StreamStages st;
  st.read = [](int, int) {};
  st.work = [](int i, int, int) {
    if (i == 4) throw std::runtime_error("out of memory");
  };
  st.deliver = [&](int, int) { ++delivered; };
  EXPECT_THROW(RunOrderedStream(1000, 2, 4, st), std::runtime_error);
  EXPECT_LE(delivered.load(), 4);
  EXPECT_EQ(RunOrderedStream(0, 2, 4, st), 0);
}

}  // namespace
}  // namespace rigcal
