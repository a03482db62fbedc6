// The opinion state of an episode at step k, stacked over agents.
#pragma once

#include <Eigen/Core>

namespace og {

struct OpinionState {
  Eigen::VectorXd z;       // z_k, stacked over agents
  Eigen::VectorXd zbar;    // z_{k-1} (z_0 at k = 0)
  Eigen::VectorXd lambda;  // lambda_k per agent
};

}  // namespace og
