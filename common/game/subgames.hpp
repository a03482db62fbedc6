// Subgames: one iLQ game per combination of options (l_1, ..., l_N), player
// i's cost being c_I + c_D(l_i) (model.md section 4). For N players with M_i
// options each there are prod_i M_i of them. With solver.max_players > 0
// only the games of interaction groups (game/interaction_groups.hpp) are
// solved: one per combination of each group's cars' options, and every
// consumer (the opinions, the planners) reads them group by group
// (GroupGames), never as combinations of every car's options.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "game/ilq_solver.hpp"

namespace og {

// The option structure of a scenario: M_i per player, where each player's
// opinion block sits in the stacked opinion vector z = (z^1, ..., z^N), and
// the enumeration of option combinations (player 1's option varies slowest,
// so two players with two options give (1,1), (1,2), (2,1), (2,2)). The
// combinations are enumerated only up to kMaxCombos of them: the layout of
// every car of a large scenario has its offsets but no combinations (with
// interaction groups nothing asks for them; GroupGames has each group's).
class OptionLayout {
 public:
  static constexpr long long kMaxCombos = 1 << 20;
  explicit OptionLayout(std::vector<int> options_per_player);

  int num_players() const { return static_cast<int>(m_.size()); }
  int num_options(int i) const { return m_[i]; }
  int offset(int i) const { return offset_[i]; }  // first entry of z^i in z
  int total() const { return total_; }            // sum_i M_i
  // prod_i M_i, saturated at kMaxCombos + 1
  long long count() const { return count_; }
  bool enumerated() const { return count_ <= kMaxCombos; }
  // the number of combinations; throws std::length_error past kMaxCombos
  int num_combos() const;
  const std::vector<int>& combo(int c) const { return combos_[c]; }  // l_i per player
  int combo_index(const std::vector<int>& options) const;
  // the combination equal to c except that player i chooses option l
  int with_option(int c, int i, int l) const { return c + (l - combos_[c][i]) * stride_[i]; }

 private:
  std::vector<int> m_, offset_, stride_;
  int total_ = 0;
  long long count_ = 1;
  std::vector<std::vector<int>> combos_;
};

// The games one interaction group's cars play at one step: the group's
// vehicles (0-based, ascending), the options each of them has in these games
// (every option of its scenario, or under planner.reachable_games those it
// can still reach), and one solution per combination of them, in the group's
// own coordinates (its cars' states and controls stacked in member order;
// option a of member k is its scenario option options[k][a]). Without groups there is one group of
// every car, whose combinations are the subgames. The opinions and planners
// of the group's cars read these alone (opinion/ginod.hpp,
// planning/qmdp.hpp). The solutions belong to the SubgameSet that made the
// view and hold until its next step.
struct GroupGames {
  std::vector<int> members;
  std::vector<std::vector<int>> options;  // per member: its scenario options, ascending
  OptionLayout layout{std::vector<int>{1}};
  std::vector<const SubgameSolution*> solutions;  // per combination; empty: not solved
  bool every_car = false;                         // the game of every car (no groups)

  int num_combos() const { return layout.num_combos(); }
  const SubgameSolution& solution(int c) const { return *solutions[c]; }
  bool solved() const { return !solutions.empty(); }
  // combination c as each member's scenario option
  std::vector<int> scenario_combo(int c) const;
  bool all_ok() const;
  // A readable list of the games that failed and why ("" if none).
  std::string failures() const;
  // The group's part of a state of every car (kNx per member, in order).
  JointState local(const JointState& x) const;
};

// Everything that defines the subgames: the solver settings (with every
// player's dynamics) and each player's cost for each of its options.
struct GameSpec {
  IlqSettings settings;
  std::vector<std::vector<PlayerCost>> option_costs;  // [player][option]
  // With interaction groups, the options vehicle i has in a step's games at
  // its state then: ascending indices into option_costs[i], at least one
  // (planner.reachable_games: the booths it can still reach,
  // episode/problem.cpp). Unset: every option.
  std::function<std::vector<int>(int vehicle, const VehState& xi)> options_at;

  OptionLayout layout() const;
};

class SubgameSet {
 public:
  explicit SubgameSet(const GameSpec& spec);

  const OptionLayout& layout() const { return layout_; }
  int num_combos() const { return layout_.num_combos(); }

  // Solves every subgame from x (warm-started from the previous call when the
  // scenario asks for it). Returns true if every subgame solved. With
  // threads > 1 the subgames are solved on that many threads (subgame c on
  // thread c mod threads); each subgame's solver is its own, so the result
  // is the same bits as on one thread.
  bool solve_all(const JointState& x, int threads = 1);
  // solve_all without begin_step(): the step's games after begin_step() and
  // set_needed() (an agent with interaction groups).
  bool solve_step(const JointState& x, int threads = 1);

  // The same step one subgame at a time, for agents that share the solving
  // (episode/shared_solving.hpp): begin_step() forgets the last step's
  // solutions (they stay the warm starts), solve(c, x) solves subgame c, and
  // install(c, s) takes subgame c's solution from another agent that solved
  // it from the same x and the same warm start, so that the step ends exactly
  // as solve_all(x) would have.
  void begin_step();
  const SubgameSolution& solve(int c, const JointState& x);
  void install(int c, SubgameSolution s);
  bool has(int c) const { return have_[c] != 0; }
  int missing() const;

  // Exhaustive only: subgame c of the combinations of every car's options.
  const SubgameSolution& solution(int c) const { return *results_[c]; }
  bool all_ok() const;
  // A readable list of the subgames that failed and why ("" if none).
  std::string failures() const;

  // This step's games by group, solved or not (GroupGames::solved): with
  // interaction groups every group of the step (after the step's solve;
  // made once per step), otherwise one group of every car.
  std::vector<GroupGames> by_group() const;

  // Interaction groups (solver.max_players > 0): whether they are on, this
  // step's groups (after the first solve of the step), and how many group
  // games the step has solved so far. With groups there are no combinations
  // of every car's options: num_combos(), solve(c), solution(c), install(c)
  // and has(c) are for the exhaustive game (and shared solving) only, and
  // the steps are solved by solve_all.
  bool grouped() const { return spec_.settings.solver.max_players > 0; }
  // With groups: solve only the games of the groups that hold a vehicle
  // marked here (empty: all). The other groups are left unsolved: a car's
  // plan and opinion read only its own group's games, so an agent that
  // needs only its own vehicle's plan and opinion can leave the other
  // groups out and still decide the same bits.
  void set_needed(std::vector<bool> vehicles) { needed_ = std::move(vehicles); }
  bool needed_group(int g) const;
  const std::vector<std::vector<int>>& groups() const { return groups_; }
  int group_games_solved() const { return unit_solves_; }
  // Bytes of solver state and solutions this set holds (its games' warm
  // starts and the exhaustive subgames' slots): what a step keeps in memory.
  std::size_t state_bytes() const;

 private:
  // One game of a group's cars for one combination of their options: its
  // solver, cached across steps while the group stays (the warm start).
  struct Unit {
    std::optional<IlqSolver> solver;        // made at the first solve
    const SubgameSolution* last = nullptr;  // its last solution
    int solved_step = -1;                   // the step it was last solved in
  };
  using UnitKey = std::vector<int>;  // the group's vehicles, then their options
  using UnitEntry = std::map<UnitKey, Unit>::value_type;
  // this step's groups and the options of their cars at x, as views
  // without their solutions
  void plan_groups(const JointState& x);
  UnitEntry& unit(const UnitKey& key);  // made on first use
  // solves it from x (touches only this entry: safe on a worker thread)
  void solve_unit(UnitEntry& entry, const JointState& x);
  // the key of the game of `members` choosing `options` (one per member)
  static UnitKey key_of(const std::vector<int>& members, const std::vector<int>& options);

  GameSpec spec_;
  OptionLayout layout_;
  std::vector<IlqSolver> solvers_;  // exhaustive: one per combination
  std::vector<const SubgameSolution*> results_;
  std::vector<SubgameSolution> installed_;  // per subgame: the last one received
  std::vector<char> have_;                  // per subgame: solved or received this step
  // interaction groups
  std::map<UnitKey, Unit> units_;
  std::vector<std::vector<int>> groups_;
  std::vector<GroupGames> views_;  // this step's groups, after solve_step
  std::vector<bool> needed_;
  bool groups_planned_ = false;
  int step_ = 0;  // counts begin_step()
  int unit_solves_ = 0;
};

}  // namespace og
