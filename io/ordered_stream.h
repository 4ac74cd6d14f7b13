// A stream of items through three stages, for work that must keep up with a sensor (issue 29's
// streaming fuse; docs/apply.md, "Streaming"): `read` on one thread that runs ahead of the work,
// `work` on `workers` threads at once, `deliver` on the calling thread in the items' order. Each item
// in flight occupies one of a fixed number of slots, and a slot is reused for a later item, so the
// buffers an item needs are allocated once per slot, not once per item.
//
// An item whose read or work throws rigcal::Error is not delivered: `failed` gets its index and the
// message (the stream goes on). Any other exception stops the stream and is rethrown after every
// thread has finished.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace rigcal {

struct StreamStages {
  std::function<void(int item, int slot)> read;
  std::function<void(int item, int slot, int worker)> work;
  std::function<void(int item, int slot)> deliver;
  std::function<void(int item, const std::string& what)> failed;
};
// Runs items 0..n-1 through the stages with `slots` slots (at least workers + 1, so that one item
// can be read while every worker works); returns the number of items that failed.
int RunOrderedStream(int n, int workers, int slots, const StreamStages& stages);

// The same with typed slots: `slots` of them made once by default construction.
template <typename Slot>
int RunOrderedStream(int n, int workers, std::vector<Slot>* slots,
                     const std::function<void(int item, Slot& slot)>& read,
                     const std::function<void(int item, Slot& slot, int worker)>& work,
                     const std::function<void(int item, Slot& slot)>& deliver,
                     const std::function<void(int item, const std::string& what)>& failed) {
  std::vector<Slot>& s = *slots;
  return RunOrderedStream(n, workers, static_cast<int>(s.size()),
                          {[&](int i, int k) { read(i, s[static_cast<size_t>(k)]); },
                           [&](int i, int k, int w) { work(i, s[static_cast<size_t>(k)], w); },
                           [&](int i, int k) { deliver(i, s[static_cast<size_t>(k)]); }, failed});
}

}  // namespace rigcal
