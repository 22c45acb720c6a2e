#pragma once
// An exception that leaves an OpenMP region ends the process (std::terminate): a region
// whose threads allocate (and may meet std::bad_alloc) runs each piece of work through
// ParallelErrors::run, which keeps the first exception, and calls rethrow() after the
// region, so that the caller's handler ("out of memory while ...", exit 2) sees it. Once
// one piece has failed the others are skipped: a thread's buffers may be half grown.
#include <atomic>
#include <exception>

namespace pfsph {

class ParallelErrors {
 public:
  template <class F>
  void run(F&& work) noexcept {
    if (failed_.load(std::memory_order_relaxed)) return;
    try {
      work();
    } catch (...) {
      keep(std::current_exception());
    }
  }
  void rethrow() const {
    if (first_) std::rethrow_exception(first_);
  }

 private:
  void keep(std::exception_ptr e) noexcept {
#pragma omp critical(pfsph_parallel_errors)
    if (!first_) first_ = e;
    failed_.store(true, std::memory_order_relaxed);
  }
  std::exception_ptr first_;
  std::atomic<bool> failed_{false};
};

}  // namespace pfsph
