#include "cost/cost_terms.hpp"

#include <numeric>

namespace og {

Obstacles::Obstacles(std::vector<Circle> circles) {
  Index o;
  o.circles = std::move(circles);
  const int n = static_cast<int>(o.circles.size());
  o.order.resize(n);
  std::iota(o.order.begin(), o.order.end(), 0);
  std::stable_sort(o.order.begin(), o.order.end(),
                   [&](int i, int j) { return o.circles[i].cx < o.circles[j].cx; });
  double rmax = 0.0;
  for (int i : o.order) {
    o.sorted_cx.push_back(o.circles[i].cx);
    rmax = std::max(rmax, std::abs(o.circles[i].radius));
  }
  // a relative and an absolute margin far above the rounding of the
  // distance test, so that a circle left out is surely not entered
  o.reach = rmax * (1.0 + 1e-9) + 1e-6;
  index_ = std::make_shared<const Index>(std::move(o));
}

}  // namespace og
