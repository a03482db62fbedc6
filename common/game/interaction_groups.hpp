// Interaction groups (solver.max_players): past a few cars, exhaustive
// enumeration of every car's options in every game costs (options)^(cars)
// games of (cars) players each step, and the cost of one game grows as about
// the fourth power of its players (tests/README.md "Scaling with the number of cars").
// With max_players K > 0 the cars are split each step into groups of at most
// K cars that drive near each other, and only the option combinations within
// each group are solved, as games of the group's cars alone
// (SubgameSet assembles every full combination from them). Cars in different
// groups do not see each other in their games; the safety filter still keeps
// every car apart from all the others.
#pragma once

#include <vector>

#include "model/joint.hpp"

namespace og {

// The groups at x, each a list of vehicles (0-based, ascending), the groups
// ordered by their first vehicle. The cars are taken in driving order (px
// from the front, ties by index); wherever two consecutive cars are more than
// `gap` metres apart the order is cut. A run still longer than max_players
// is cut into as few pieces as fit, at the cuts that keep the closest pair
// cut as far apart as possible (ties: the earliest cuts). max_players <= 0:
// one group of every car. A state that is not finite gives one group of
// every car too (nothing is solved from it).
std::vector<std::vector<int>> interaction_groups(const JointState& x, int max_players, double gap);

}  // namespace og
