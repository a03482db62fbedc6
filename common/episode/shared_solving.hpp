// Shared subgame solving: the GiNOD agents of an episode split each step's
// subgames between them, each solves its share from x_k and publishes the
// solutions, and each builds its step from its own and the received ones,
// solving whatever did not arrive in time itself. A subgame's solution
// depends only on x_k, the scenario and its warm start (the previous step's
// solution of the same subgame, whoever solved it), so the step is the same
// whoever solved what: the distributed run stays equal to og_sim.
//
// This file is the transport-free part: who solves which subgame, and a
// solution to and from the flat form the protocol carries (SolutionMsg,
// episode/messages.hpp), with every check a received sample needs.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "episode/messages.hpp"
#include "game/subgames.hpp"

namespace og {

// The sharers: the vehicles (0-based, ascending) whose agents take a share,
// as the world's state for the step names them, so that every agent
// computes the same split. Subgame c goes to sharers[c mod m]: the shares
// differ by at most one subgame, and every subgame has one solver.
int solver_of(int subgame, const std::vector<int>& sharers);
std::vector<int> share_of(int vehicle, const std::vector<int>& sharers, int subgames);

// Whether this game's subgames can be shared: their solutions fit the
// protocol's bounds, and they are whole games (not assembled from
// interaction groups, solver.max_players > 0, whose games change with the
// step and are small enough for every agent to solve). If not, why.
std::optional<std::string> cannot_share(const OptionLayout& layout, const SolverConfig& solver);

// Subgame c's solution as the protocol carries it (the envelope: agent,
// vehicle, episode, step and digest are the caller's).
SolutionMsg encode_solution(const SubgameSolution& s, const OptionLayout& layout, int c);

// A received solution back, checked against the game this agent plays: the
// subgame exists and names the same options, every size is the one of this
// layout and horizon, every number is finite. Returns why it was refused,
// or the solution (the envelope is the caller's to check).
struct DecodedSolution {
  std::optional<SubgameSolution> solution;
  std::string refused;  // why, if no solution
};
DecodedSolution decode_solution(const SolutionMsg& m, const OptionLayout& layout, int horizon);

}  // namespace og
