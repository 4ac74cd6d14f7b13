#include "io/ordered_stream.h"

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <thread>
#include <utility>

#include "io/error.h"

namespace rigcal {

namespace {

// The stream's shared state; every field is guarded by `mutex`, and every change is announced on
// `changed` (few threads, few items per second: one condition variable is enough).
class StreamState {
 public:
  explicit StreamState(int slots) {
    for (int k = 0; k < slots; ++k) free_.push_back(k);
  }
  // Reader: the next free slot, or -1 when the stream stopped.
  int TakeFreeSlot() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return stop_ || !free_.empty(); });
    if (stop_) return -1;
    const int k = free_.front();
    free_.pop_front();
    return k;
  }
  void Read(int item, int slot) { Announce([&] { to_work_.emplace_back(item, slot); }); }
  void ReadingFinished() { Announce([&] { reading_finished_ = true; }); }
  // Worker: the next item to work on (item, slot), or item -1 when there is none and will be none.
  std::pair<int, int> TakeWork() {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return stop_ || !to_work_.empty() || reading_finished_; });
    if (stop_ || to_work_.empty()) return {-1, -1};
    const std::pair<int, int> w = to_work_.front();
    to_work_.pop_front();
    return w;
  }
  // Reader or worker: item finished (what is empty when it succeeded).
  void Done(int item, int slot, std::string what) { Announce([&] { done_[item] = {slot, std::move(what)}; }); }
  // The calling thread: waits for item; false when the stream stopped.
  bool WaitFor(int item, int* slot, std::string* what) {
    std::unique_lock<std::mutex> lock(mutex_);
    changed_.wait(lock, [&] { return stop_ || done_.count(item) > 0; });
    if (stop_) return false;
    *slot = done_.at(item).first, *what = std::move(done_.at(item).second);
    done_.erase(item);
    return true;
  }
  void Release(int slot) { Announce([&] { free_.push_back(slot); }); }
  // Any thread: an exception that is not one item's ends the stream.
  void Stop(std::exception_ptr e) {
    Announce([&] {
      if (!fatal_) fatal_ = e;
      stop_ = true;
    });
  }
  std::exception_ptr Fatal() {
    std::lock_guard<std::mutex> lock(mutex_);
    return fatal_;
  }

 private:
  template <typename F>
  void Announce(F change) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      change();
    }
    changed_.notify_all();
  }
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<int> free_;
  std::deque<std::pair<int, int>> to_work_;
  std::map<int, std::pair<int, std::string>> done_;
  bool reading_finished_ = false, stop_ = false;
  std::exception_ptr fatal_;
};

// Runs f; an item's failure (rigcal::Error) is returned as its message, anything else stops the stream.
template <typename F>
bool Guarded(StreamState* state, F f, std::string* what) {
  try {
    f();
    return true;
  } catch (const Error& e) {
    *what = e.what();
    if (what->empty()) *what = "failed";
    return true;
  } catch (...) {
    state->Stop(std::current_exception());
    return false;
  }
}

void ReadAll(int n, const StreamStages& st, StreamState* state) {
  for (int i = 0; i < n; ++i) {
    const int k = state->TakeFreeSlot();
    if (k < 0) return;
    std::string what;
    if (!Guarded(state, [&] { st.read(i, k); }, &what)) return;
    if (what.empty()) state->Read(i, k);
    else state->Done(i, k, what);
  }
  state->ReadingFinished();
}

void WorkAll(int worker, const StreamStages& st, StreamState* state) {
  for (;;) {
    const std::pair<int, int> w = state->TakeWork();  // item, slot
    if (w.first < 0) return;
    std::string what;
    if (!Guarded(state, [&] { st.work(w.first, w.second, worker); }, &what)) return;
    state->Done(w.first, w.second, what);
  }
}

}  // namespace

int RunOrderedStream(int n, int workers, int slots, const StreamStages& st) {
  if (n <= 0) return 0;
  workers = std::max(1, workers);
  StreamState state(std::max(slots, workers + 1));
  std::vector<std::thread> threads;
  threads.emplace_back(ReadAll, n, std::cref(st), &state);
  for (int w = 0; w < workers; ++w) threads.emplace_back(WorkAll, w, std::cref(st), &state);
  int failed = 0;
  try {
    for (int i = 0; i < n; ++i) {
      int slot = -1;
      std::string what;
      if (!state.WaitFor(i, &slot, &what)) break;
      if (what.empty() && !Guarded(&state, [&] { st.deliver(i, slot); }, &what)) break;
      if (!what.empty()) {
        ++failed;
        if (st.failed) st.failed(i, what);
      }
      state.Release(slot);
    }
  } catch (...) {
    state.Stop(std::current_exception());
  }
  state.Stop(nullptr);  // every thread leaves its wait
  for (std::thread& t : threads) t.join();
  if (const std::exception_ptr e = state.Fatal()) std::rethrow_exception(e);
  return failed;
}

}  // namespace rigcal
