// Independent work items on a few threads, results handed back in index
// order on the calling thread.
//
// Each worker builds its own state once (a RigSession: the speed table is
// the costly part) and takes the next index from an atomic counter; the
// caller waits on a condition variable and emits finished items in index
// order, so what it reports (and stores) does not depend on scheduling. An
// exception in a worker stops the others and is rethrown on the caller;
// `abort` stops them between items.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

namespace amb::campaign {

/// 0 -> hardware concurrency; never more threads than items.
inline int worker_count(int requested, int items) {
  int n = requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(1, std::min(n, items));
}

/// make_state() runs once per worker (on the worker), work(state, i) once per
/// item, emit(i, result) on the caller in index order. Returns false when
/// aborted (the items emitted so far are complete).
template <class State, class Result>
bool run_indexed(int n_items, int threads, const std::function<State()>& make_state,
                 const std::function<Result(State&, int)>& work,
                 const std::function<void(int, Result&)>& emit, const std::atomic<bool>* abort) {
  std::vector<std::optional<Result>> done(static_cast<size_t>(n_items));
  std::atomic<int> next{0};
  std::atomic<bool> stop{false};
  std::mutex m;
  std::condition_variable cv;
  std::exception_ptr error;
  auto stopped = [&] { return stop.load() || (abort != nullptr && abort->load()); };
  auto worker = [&] {
    try {
      State st = make_state();
      for (int i = next++; i < n_items && !stopped(); i = next++) {
        Result r = work(st, i);
        std::lock_guard<std::mutex> lk(m);
        done[static_cast<size_t>(i)] = std::move(r);
        cv.notify_all();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lk(m);
      if (!error) error = std::current_exception();
      stop = true;
      cv.notify_all();
    }
    std::lock_guard<std::mutex> lk(m);
    cv.notify_all();
  };
  const int n_threads = worker_count(threads, n_items);
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(n_threads));
  for (int t = 0; t < n_threads; ++t) pool.emplace_back(worker);
  int emitted = 0;
  std::exception_ptr emit_error;
  while (emitted < n_items) {
    std::unique_lock<std::mutex> lk(m);
    cv.wait_for(lk, std::chrono::milliseconds(50),
                [&] { return done[static_cast<size_t>(emitted)].has_value() || error || stopped(); });
    if (error) break;
    if (!done[static_cast<size_t>(emitted)].has_value()) {
      if (stopped()) break;
      continue;
    }
    Result r = std::move(*done[static_cast<size_t>(emitted)]);
    done[static_cast<size_t>(emitted)].reset();
    lk.unlock();
    try {
      emit(emitted, r);
    } catch (...) {
      emit_error = std::current_exception();
      stop = true;
      break;
    }
    ++emitted;
  }
  if (emitted < n_items) stop = true;
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  if (emit_error) std::rethrow_exception(emit_error);
  return emitted == n_items;
}

}  // namespace amb::campaign
