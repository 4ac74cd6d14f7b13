// Runs independent work items on all cores (the machines here have two). Items are claimed one at a
// time, so uneven items balance; an exception in an item is rethrown after all threads stop.
#pragma once

#include <functional>

namespace rigcal {

// Number of worker threads to use: `requested` if > 0, else the hardware's count (at least 1).
int WorkerThreads(int requested = 0);
// Calls f(i) for i in [0, n) on `threads` threads (0 = all cores).
void ParallelFor(int n, const std::function<void(int)>& f, int threads = 0);

}  // namespace rigcal
