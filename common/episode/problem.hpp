// From a scenario to the objects of the planning library: the one place that
// reads a Scenario for the planning core (which itself knows nothing of
// scenario files), and the one place that builds an episode's initial state.
#pragma once

#include "opinion/opinion_state.hpp"
#include "planning/agent_planner.hpp"
#include "scenario/scenario.hpp"

namespace og {

// M_i per vehicle, and the enumeration of the option combinations.
OptionLayout option_layout(const Scenario& s);

// The subgames (every player's cost for each of its options, the solver with
// every vehicle's dynamics) and the planners' settings.
GameSpec game_spec(const Scenario& s);
QmdpSettings qmdp_settings(const Scenario& s);
PlanningProblem planning_problem(const Scenario& s);

// x_0: every vehicle's x0, stacked; with symmetry.start_sigma, moved by a
// seeded draw that keeps every rule the written start keeps (drawn again
// otherwise; std::invalid_argument if 1000 draws do not).
JointState initial_state(const Scenario& s);

// z_0 with the seeded symmetry breaking applied (model.md section 9.2):
// z_0 + sigma n, n ~ N(0, I) from PortableNormal(seed), drawn in agent then
// option order.
Eigen::VectorXd initial_opinions(const Scenario& s);

// The opinion state at k = 0: z_0 as above, zbar = z_{-1} = z_0, lambda_0.
OpinionState initial_opinion_state(const Scenario& s);

}  // namespace og
