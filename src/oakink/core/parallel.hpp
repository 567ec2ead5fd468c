#pragma once
// A dynamic parallel loop over [0, n) on std::threads: items are handed out one at a time
// (work of uneven cost balances itself), fn(i, worker) runs with worker in [0, workers).
// The first exception thrown by fn is rethrown on the calling thread after all workers stop.
#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace oakink {

// threads <= 0: all hardware threads. Never more workers than items.
// hardware_concurrency() reads /sys on glibc (an open, read and close per call, more than a
// whole hand forward pass): asked once, and only when threads <= 0.
inline int hardware_threads() {
  static const int hw = int(std::max(1u, std::thread::hardware_concurrency()));
  return hw;
}
inline int worker_count(int threads, int n) {
  return std::clamp(threads > 0 ? threads : hardware_threads(), 1, std::max(1, n));
}

template <class Fn>
void parallel_for(int n, int threads, Fn&& fn) {
  const int workers = worker_count(threads, n);
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto run = [&](int worker) {
    for (int i = next++; i < n; i = next++) {
      try {
        fn(i, worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = n;
      }
    }
  };
  if (workers == 1) {
    run(0);
  } else {
    std::vector<std::thread> pool;
    for (int w = 1; w < workers; ++w) pool.emplace_back(run, w);
    run(0);
    for (auto& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace oakink
