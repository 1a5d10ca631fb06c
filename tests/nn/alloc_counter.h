#pragma once
// A counting allocator for tests, in the spirit of Drake's LimitMalloc: the test binary replaces
// malloc/calloc/realloc/aligned allocation and the global operator new/delete with versions that
// count calls while a guard is armed. Eigen allocates through malloc, so both paths are covered.

#include <cstddef>

namespace dsrl::testing {

struct AllocationStats {
  std::size_t count = 0;      // allocations while armed
  std::size_t max_bytes = 0;  // the largest of them
};

/// Counts every allocation made (by any thread) between construction and stats()/destruction.
class AllocationGuard {
 public:
  AllocationGuard();
  ~AllocationGuard();
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;
  /// What was counted so far; disarms nothing.
  AllocationStats stats() const;
};

}  // namespace dsrl::testing
