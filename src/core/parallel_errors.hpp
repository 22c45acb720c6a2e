#pragma once
// An exception that leaves an OpenMP region ends the process (std::terminate): a region
// whose threads allocate (and may meet std::bad_alloc) runs each piece of work through
// ParallelErrors::run, which keeps the first exception, and calls rethrow() after the
// region, so that the caller's handler ("out of memory while ...", exit 2) sees it.
#include <exception>

namespace pfsph {

class ParallelErrors {
 public:
  template <class F>
  void run(F&& work) noexcept {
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
  }
  std::exception_ptr first_;
};

}  // namespace pfsph
