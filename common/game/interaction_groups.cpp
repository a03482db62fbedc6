#include "game/interaction_groups.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "model/vehicle.hpp"

namespace og {

namespace {

// Cuts a run of n cars (dist[k]: between the k-th and (k+1)-th) into exactly
// `pieces` pieces of at most k cars, maximising the smallest cut distance;
// returns the positions cut after. Pieces are tried shortest first, so
// among equal cuts the earliest are kept.
struct CutSearch {
  const std::vector<double>& dist;
  int n, k;
  double best = -1.0;
  std::vector<int> best_cuts, cuts;

  void place(int start, int pieces, double worst) {
    if (pieces == 1) {
      if (n - start <= k && worst > best) {
        best = worst;
        best_cuts = cuts;
      }
      return;
    }
    // what is left after this piece must fit into pieces - 1 pieces
    for (int end = start; end < std::min(start + k, n - 1); ++end) {
      if (n - 1 - end > (pieces - 1) * k) continue;
      if (std::min(worst, dist[end]) <= best) continue;  // cannot improve
      cuts.push_back(end);
      place(end + 1, pieces - 1, std::min(worst, dist[end]));
      cuts.pop_back();
    }
  }
};

}  // namespace

std::vector<std::vector<int>> interaction_groups(const JointState& x, int max_players, double gap) {
  const int n = static_cast<int>(x.size() / kNx);
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  if (max_players <= 0 || !x.allFinite()) {
    return {order};
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return x(kNx * a + PX) > x(kNx * b + PX); });
  std::vector<double> dist(std::max(n - 1, 0));
  for (int k = 0; k + 1 < n; ++k) {
    const int a = kNx * order[k], b = kNx * order[k + 1];
    dist[k] = std::hypot(x(a + PX) - x(b + PX), x(a + PY) - x(b + PY));
  }
  std::vector<std::vector<int>> groups;
  auto add = [&](int from, int to) {  // order[from .. to)
    std::vector<int> g(order.begin() + from, order.begin() + to);
    std::sort(g.begin(), g.end());
    groups.push_back(std::move(g));
  };
  int run = 0;
  for (int k = 0; k < n; ++k) {
    if (k + 1 < n && !(dist[k] > gap)) continue;
    // order[run .. k] is one run of cars within gap of each other
    const int len = k + 1 - run;
    if (len <= max_players) {
      add(run, k + 1);
    } else {
      std::vector<double> d(dist.begin() + run, dist.begin() + k);
      CutSearch s{d, len, max_players, -1.0, {}, {}};
      s.place(0, (len + max_players - 1) / max_players, std::numeric_limits<double>::infinity());
      int from = 0;
      for (const int c : s.best_cuts) {
        add(run + from, run + c + 1);
        from = c + 1;
      }
      add(run + from, k + 1);
    }
    run = k + 1;
  }
  std::sort(groups.begin(), groups.end(),
            [](const std::vector<int>& a, const std::vector<int>& b) { return a[0] < b[0]; });
  return groups;
}

}  // namespace og
