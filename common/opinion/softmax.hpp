// Eq. 6: an agent's opinion z^i as probabilities over its options, and the
// most likely option. The one softmax of the code base (GiNOD, the planners,
// the record and the plots all use it).
#pragma once

#include <Eigen/Core>

namespace og {

// Numerically stable: exp(z - max z) / sum.
inline Eigen::VectorXd softmax(const Eigen::Ref<const Eigen::VectorXd>& z) {
  if (z.size() == 0) return Eigen::VectorXd();
  const double m = z.maxCoeff();
  Eigen::VectorXd e = (z.array() - m).exp();
  return e / e.sum();
}

// Index of the largest entry, ties to the lowest index.
inline int argmax_lowest(const Eigen::Ref<const Eigen::VectorXd>& v) {
  int best = 0;
  for (int i = 1; i < v.size(); ++i) {
    if (v(i) > v(best)) best = i;
  }
  return best;
}

}  // namespace og
