#include "game/subgames.hpp"

#include "game/interaction_groups.hpp"

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <thread>

namespace og {

namespace {

// options 0 .. m - 1
std::vector<int> every_option(int m) {
  std::vector<int> o(m);
  for (int l = 0; l < m; ++l) o[l] = l;
  return o;
}

}  // namespace

OptionLayout::OptionLayout(std::vector<int> m) : m_(std::move(m)) {
  const int n = num_players();
  if (n == 0) throw std::invalid_argument("OptionLayout: no players");
  offset_.resize(n);
  stride_.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    if (m_[i] < 1) throw std::invalid_argument("OptionLayout: a player has no option");
    offset_[i] = total_;
    total_ += m_[i];
    count_ = std::min(count_ * m_[i], kMaxCombos + 1);
  }
  if (!enumerated()) return;
  int stride = 1;
  for (int i = n - 1; i >= 0; --i) {
    stride_[i] = stride;
    stride *= m_[i];
  }
  combos_.resize(stride);
  for (int c = 0; c < stride; ++c) {
    combos_[c].resize(n);
    for (int i = 0; i < n; ++i) combos_[c][i] = (c / stride_[i]) % m_[i];
  }
}

int OptionLayout::num_combos() const {
  if (!enumerated()) {
    throw std::length_error("OptionLayout: " + std::to_string(num_players()) +
                            " players have more than " + std::to_string(kMaxCombos) +
                            " combinations of options; only interaction groups "
                            "(solver.max_players) can plan for them");
  }
  return static_cast<int>(count_);
}

OptionLayout GameSpec::layout() const {
  std::vector<int> m;
  for (const auto& costs : option_costs) m.push_back(static_cast<int>(costs.size()));
  return OptionLayout(std::move(m));
}

int OptionLayout::combo_index(const std::vector<int>& l) const {
  int c = 0;
  for (int i = 0; i < num_players(); ++i) c += l[i] * stride_[i];
  return c;
}

SubgameSet::SubgameSet(const GameSpec& spec) : spec_(spec), layout_(spec.layout()) {
  if (grouped()) return;  // no combinations of every car's options
  if (!layout_.enumerated()) {
    throw std::invalid_argument(
        "SubgameSet: " + std::to_string(layout_.num_players()) + " players have more than " +
        std::to_string(OptionLayout::kMaxCombos) +
        " combinations of options to solve each step; use interaction groups "
        "(solver.max_players)");
  }
  for (int c = 0; c < layout_.num_combos(); ++c) {
    std::vector<PlayerCost> costs;
    for (int i = 0; i < layout_.num_players(); ++i) {
      costs.push_back(spec.option_costs[i][layout_.combo(c)[i]]);
    }
    solvers_.emplace_back(spec.settings, std::move(costs));
  }
  results_.assign(layout_.num_combos(), nullptr);
  installed_.resize(layout_.num_combos());
  have_.assign(layout_.num_combos(), 0);
}

bool SubgameSet::solve_all(const JointState& x, int threads) {
  begin_step();
  return solve_step(x, threads);
}

bool SubgameSet::solve_step(const JointState& x, int threads) {
  // exhaustive: subgame c on thread c mod threads; grouped: each needed
  // group's own option combinations (its games) so
  std::vector<UnitEntry*> work;
  if (grouped()) {
    plan_groups(x);
    for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
      if (!needed_group(g)) continue;
      const GroupGames& v = views_[g];
      for (int lc = 0; lc < v.num_combos(); ++lc) {
        work.push_back(&unit(key_of(v.members, v.scenario_combo(lc))));
      }
    }
  }
  const int jobs = grouped() ? static_cast<int>(work.size()) : num_combos();
  threads = std::clamp(threads, 1, std::max(jobs, 1));
  std::vector<std::exception_ptr> errors(threads);
  auto part = [&](int t) {
    try {
      for (int j = t; j < jobs; j += threads) {
        if (grouped()) {
          solve_unit(*work[j], x);
        } else {
          solve(j, x);
        }
      }
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  if (threads == 1) {
    part(0);
  } else {
    // a job touches its own solver and slots only
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(part, t);
    part(0);
    for (auto& th : pool) th.join();
  }
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  if (grouped()) {
    unit_solves_ += jobs;  // counted here: the jobs ran on several threads
    // the step's solutions, in its views: `work` holds the needed groups'
    // games in group and combination order
    auto next = work.begin();
    for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
      if (!needed_group(g)) continue;
      GroupGames& v = views_[g];
      for (int lc = 0; lc < v.num_combos(); ++lc) v.solutions.push_back((*next++)->second.last);
    }
  }
  return all_ok();
}

void SubgameSet::begin_step() {
  std::fill(have_.begin(), have_.end(), 0);
  ++step_;
  groups_planned_ = false;
  views_.clear();
  // group games not solved last step are gone with their group
  for (auto it = units_.begin(); it != units_.end();) {
    it = it->second.solved_step < step_ - 1 ? units_.erase(it) : std::next(it);
  }
}

const SubgameSolution& SubgameSet::solve(int c, const JointState& x) {
  if (grouped()) {
    throw std::logic_error(
        "SubgameSet::solve: with interaction groups a step is solved by solve_all");
  }
  // the warm start is this subgame's last solution, whoever solved it
  results_[c] = &solvers_[c].solve(x, results_[c]);
  have_[c] = 1;
  return *results_[c];
}

void SubgameSet::plan_groups(const JointState& x) {
  groups_ =
      interaction_groups(x, spec_.settings.solver.max_players, spec_.settings.solver.group_gap);
  views_.clear();
  for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
    GroupGames v;
    v.members = groups_[g];
    std::vector<int> counts;
    for (const int i : v.members) {
      // only the cars whose games are solved need the check
      if (spec_.options_at && needed_group(g) && x.allFinite()) {
        std::vector<int> o = spec_.options_at(i, x.segment<kNx>(kNx * i));
        const bool valid = !o.empty() && std::is_sorted(o.begin(), o.end()) &&
                           std::adjacent_find(o.begin(), o.end()) == o.end() && o.front() >= 0 &&
                           o.back() < layout_.num_options(i);
        if (!valid) {
          throw std::logic_error("SubgameSet: options_at gave vehicle " + std::to_string(i + 1) +
                                 " no valid set of options");
        }
        v.options.push_back(std::move(o));
      } else {
        v.options.push_back(every_option(layout_.num_options(i)));
      }
      counts.push_back(static_cast<int>(v.options.back().size()));
    }
    v.layout = OptionLayout(std::move(counts));
    views_.push_back(std::move(v));
  }
  groups_planned_ = true;
}

bool SubgameSet::needed_group(int g) const {
  if (needed_.empty()) return true;
  for (const int i : groups_[g]) {
    if (i < static_cast<int>(needed_.size()) && needed_[i]) return true;
  }
  return false;
}

SubgameSet::UnitKey SubgameSet::key_of(const std::vector<int>& members,
                                       const std::vector<int>& options) {
  UnitKey key(members);
  key.insert(key.end(), options.begin(), options.end());
  return key;
}

SubgameSet::UnitEntry& SubgameSet::unit(const UnitKey& key) {
  return *units_.try_emplace(key).first;
}

void SubgameSet::solve_unit(UnitEntry& entry, const JointState& x) {
  const UnitKey& key = entry.first;
  Unit& u = entry.second;
  const int m = static_cast<int>(key.size() / 2);
  if (!u.solver) {
    IlqSettings set = spec_.settings;
    set.vehicles.clear();
    std::vector<PlayerCost> costs;
    for (int a = 0; a < m; ++a) {
      set.vehicles.push_back(spec_.settings.vehicles[key[a]]);
      costs.push_back(spec_.option_costs[key[a]][key[m + a]]);
    }
    u.solver.emplace(set, std::move(costs));
  }
  JointState xg(kNx * m);
  for (int a = 0; a < m; ++a) xg.segment<kNx>(kNx * a) = x.segment<kNx>(kNx * key[a]);
  u.last = &u.solver->solve(xg, u.last);
  u.solved_step = step_;
}

void SubgameSet::install(int c, SubgameSolution s) {
  if (grouped()) throw std::logic_error("SubgameSet::install: not with interaction groups");
  installed_[c] = std::move(s);
  results_[c] = &installed_[c];
  have_[c] = 1;
}

int SubgameSet::missing() const {
  return static_cast<int>(std::count(have_.begin(), have_.end(), 0));
}

std::vector<GroupGames> SubgameSet::by_group() const {
  std::vector<GroupGames> out;
  if (!grouped()) {
    GroupGames g;
    for (int i = 0; i < layout_.num_players(); ++i) {
      g.members.push_back(i);
      g.options.push_back(every_option(layout_.num_options(i)));
    }
    g.layout = layout_;
    g.every_car = true;
    if (missing() == 0) g.solutions = results_;
    out.push_back(std::move(g));
    return out;
  }
  if (!groups_planned_) return out;
  return views_;
}

bool SubgameSet::all_ok() const {
  if (grouped()) {
    const std::vector<GroupGames>& gs = views_;
    if (!groups_planned_ || gs.empty()) return false;
    for (int g = 0; g < static_cast<int>(gs.size()); ++g) {
      if (needed_group(g) && !gs[g].all_ok()) return false;
    }
    return true;
  }
  for (int c = 0; c < num_combos(); ++c) {
    if (!have_[c] || !results_[c] || !results_[c]->ok) return false;
  }
  return true;
}

std::string SubgameSet::failures() const {
  if (grouped()) {
    const std::vector<GroupGames>& gs = views_;
    if (!groups_planned_ || gs.empty()) return "the groups' games were not solved this step";
    std::string out;
    for (int g = 0; g < static_cast<int>(gs.size()); ++g) {
      if (!needed_group(g)) continue;
      const std::string f = gs[g].failures();
      if (f.empty()) continue;
      if (!out.empty()) out += "; ";
      out += f;
    }
    return out;
  }
  std::string out;
  for (int c = 0; c < num_combos(); ++c) {
    const auto* r = have_[c] ? results_[c] : nullptr;
    if (r && r->ok) continue;
    if (!out.empty()) out += "; ";
    out += "subgame (";
    for (int i = 0; i < layout_.num_players(); ++i) {
      if (i > 0) out += ',';
      out += std::to_string(layout_.combo(c)[i] + 1);
    }
    out += "): " + (r ? r->error : std::string("not solved this step"));
  }
  return out;
}

namespace {

std::size_t solution_bytes(const SubgameSolution& s) {
  std::size_t b = sizeof(SubgameSolution) + s.error.capacity();
  for (const auto& x : s.xs) b += sizeof(double) * x.size();
  for (const auto& u : s.us) b += sizeof(double) * u.size();
  b += sizeof(double) * s.cost.size();
  for (const auto* zs : {&s.Z0, &s.Z1}) {
    for (const auto& z : *zs) b += sizeof(double) * z.size();
  }
  for (const auto* zs : {&s.zeta0, &s.zeta1}) {
    for (const auto& z : *zs) b += sizeof(double) * z.size();
  }
  return b;
}

}  // namespace

std::size_t SubgameSet::state_bytes() const {
  std::size_t b = 0;
  for (const auto& [key, u] : units_) {
    if (u.last) b += solution_bytes(*u.last);
  }
  for (const auto* r : results_) {
    if (r) b += solution_bytes(*r);
  }
  for (const auto& s : installed_) b += solution_bytes(s);
  return b;
}

// ------------------------------------------------------------- GroupGames

std::vector<int> GroupGames::scenario_combo(int c) const {
  std::vector<int> l = layout.combo(c);
  for (int a = 0; a < static_cast<int>(l.size()); ++a) l[a] = options[a][l[a]];
  return l;
}

bool GroupGames::all_ok() const {
  if (!solved()) return false;
  for (const auto* s : solutions) {
    if (!s || !s->ok) return false;
  }
  return true;
}

std::string GroupGames::failures() const {
  std::string who;
  for (const int i : members) {
    if (!who.empty()) who += ',';
    who += std::to_string(i + 1);
  }
  if (!solved()) return "the games of cars " + who + ": not solved this step";
  std::string out;
  for (int c = 0; c < num_combos(); ++c) {
    const auto* r = solutions[c];
    if (r && r->ok) continue;
    if (!out.empty()) out += "; ";
    out += every_car ? "subgame (" : "the game of cars " + who + " choosing (";
    const std::vector<int> l = scenario_combo(c);
    for (int a = 0; a < layout.num_players(); ++a) {
      if (a > 0) out += ',';
      out += std::to_string(l[a] + 1);
    }
    out += "): " + (r ? r->error : std::string("no plan"));
  }
  return out;
}

JointState GroupGames::local(const JointState& x) const {
  JointState out(kNx * static_cast<int>(members.size()));
  for (int a = 0; a < static_cast<int>(members.size()); ++a) {
    out.segment<kNx>(kNx * a) = x.segment<kNx>(kNx * members[a]);
  }
  return out;
}

}  // namespace og
