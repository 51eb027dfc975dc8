#pragma once
// Internal to the grain system's two sources (dem_system.cpp: set-up, integration, neighbour
// list, diagnostics; dem_system_forces.cpp: the pair loop and the platens). Not an interface.
#include <Eigen/Core>

#include "sim/contact/registry.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace tx::sim::detail {
// Below this many grains the OpenMP barriers cost more than the work: run serially.
constexpr Eigen::Index kParallelMin = 1000;
inline int thread_count(Eigen::Index n) {
#ifdef _OPENMP
  return n >= kParallelMin ? omp_get_max_threads() : 1;
#else
  (void)n;
  return 1;
#endif
}
inline int thread_id() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}
// history doubles per list entry (the largest law's)
constexpr int kHist = contact::kMaxHistory;
}  // namespace tx::sim::detail
