// Order statistics of timing samples: one definition of each, for every
// figure the project reports.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace og {

// The median of sorted samples: the middle one, or the mean of the middle
// pair (0 for none).
inline double median_of_sorted(const std::vector<double>& sorted) {
  if (sorted.empty()) return 0.0;
  const std::size_t n = sorted.size();
  return n % 2 == 1 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return median_of_sorted(v);
}

// The value at rank ceil(q n) of sorted samples (nearest-rank percentile).
inline double nearest_rank(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const auto n = static_cast<double>(sorted.size());
  auto rank = static_cast<std::size_t>(std::ceil(q * n));
  rank = std::clamp<std::size_t>(rank, 1, sorted.size());
  return sorted[rank - 1];
}

}  // namespace og
