#include "game/subgames.hpp"

#include "game/interaction_groups.hpp"

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <thread>

namespace og {

OptionLayout::OptionLayout(std::vector<int> m) : m_(std::move(m)) {
  const int n = num_players();
  if (n == 0) throw std::invalid_argument("OptionLayout: no players");
  offset_.resize(n);
  stride_.resize(n);
  int stride = 1;
  for (int i = n - 1; i >= 0; --i) {
    if (m_[i] < 1) throw std::invalid_argument("OptionLayout: a player has no option");
    stride_[i] = stride;
    stride *= m_[i];
  }
  for (int i = 0; i < n; ++i) {
    offset_[i] = total_;
    total_ += m_[i];
  }
  combos_.resize(stride);
  for (int c = 0; c < stride; ++c) {
    combos_[c].resize(n);
    for (int i = 0; i < n; ++i) combos_[c][i] = (c / stride_[i]) % m_[i];
  }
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
  if (!grouped()) {
    for (int c = 0; c < layout_.num_combos(); ++c) {
      std::vector<PlayerCost> costs;
      for (int i = 0; i < layout_.num_players(); ++i) {
        costs.push_back(spec.option_costs[i][layout_.combo(c)[i]]);
      }
      solvers_.emplace_back(spec.settings, std::move(costs));
    }
  }
  results_.assign(layout_.num_combos(), nullptr);
  installed_.resize(layout_.num_combos());
  have_.assign(layout_.num_combos(), 0);
}

bool SubgameSet::solve_all(const JointState& x, int threads) {
  begin_step();
  // exhaustive: subgame c on thread c mod threads; grouped: each needed
  // group's own option combinations (its games) so, then every full
  // combination assembled from them
  std::vector<UnitEntry*> work;
  if (grouped()) {
    plan_groups(x);
    for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
      if (!needed_group(g)) continue;
      const std::vector<int>& members = groups_[g];
      std::vector<int> m;
      for (const int i : members) m.push_back(layout_.num_options(i));
      const OptionLayout local(std::move(m));
      for (int lc = 0; lc < local.num_combos(); ++lc) {
        work.push_back(&unit(key_of(members, local.combo(lc))));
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
    for (int c = 0; c < num_combos(); ++c) assemble(c);
  }
  return all_ok();
}

void SubgameSet::begin_step() {
  std::fill(have_.begin(), have_.end(), 0);
  ++step_;
  groups_planned_ = false;
  // group games not solved last step are gone with their group
  for (auto it = units_.begin(); it != units_.end();) {
    it = it->second.solved_step < step_ - 1 ? units_.erase(it) : std::next(it);
  }
}

const SubgameSolution& SubgameSet::solve(int c, const JointState& x) {
  if (grouped()) {
    if (!groups_planned_) plan_groups(x);
    for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
      if (!needed_group(g)) continue;
      UnitEntry& u = unit(unit_key(g, c));
      if (u.second.solved_step != step_) {
        solve_unit(u, x);
        ++unit_solves_;
      }
    }
    assemble(c);
    return *results_[c];
  }
  // the warm start is this subgame's last solution, whoever solved it
  results_[c] = &solvers_[c].solve(x, results_[c]);
  have_[c] = 1;
  return *results_[c];
}

void SubgameSet::plan_groups(const JointState& x) {
  groups_ =
      interaction_groups(x, spec_.settings.solver.max_players, spec_.settings.solver.group_gap);
  groups_planned_ = true;
  x_ = x;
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

SubgameSet::UnitKey SubgameSet::unit_key(int group, int c) const {
  const std::vector<int>& members = groups_[group];
  std::vector<int> options;
  for (const int i : members) options.push_back(layout_.combo(c)[i]);
  return key_of(members, options);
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

void SubgameSet::assemble(int c) {
  const int n = layout_.num_players();
  SubgameSolution& out = installed_[c];
  out = SubgameSolution{};
  out.ok = true;
  const int K = spec_.settings.solver.horizon;
  out.xs.assign(K + 1, JointState::Zero(kNx * n));
  out.us.assign(K, JointControl::Zero(kNu * n));
  out.cost = Eigen::VectorXd::Zero(n);
  out.Z0.assign(n, Eigen::MatrixXd::Zero(kNx * n, kNx * n));
  out.Z1 = out.Z0;
  out.zeta0.assign(n, Eigen::VectorXd::Zero(kNx * n));
  out.zeta1 = out.zeta0;
  for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
    const std::vector<int>& members = groups_[g];
    const int m = static_cast<int>(members.size());
    if (!needed_group(g)) {
      // a placeholder: the cars held at x, no controls, zero cost and values
      for (const int i : members) {
        for (int k = 0; k <= K; ++k) out.xs[k].segment<kNx>(kNx * i) = x_.segment<kNx>(kNx * i);
      }
      continue;
    }
    const UnitKey key = unit_key(g, c);
    const SubgameSolution& s = *units_.at(key).last;
    out.iterations = std::max(out.iterations, s.iterations);
    if (!s.ok || static_cast<int>(s.xs.size()) != K + 1 || static_cast<int>(s.us.size()) != K) {
      if (out.ok) {
        std::string who;
        for (const int i : members) {
          if (!who.empty()) who += ',';
          who += std::to_string(i + 1);
        }
        out.error = "the game of cars " + who + ": " + (s.ok ? "no plan" : s.error);
      }
      out.ok = false;
      continue;
    }
    for (int a = 0; a < m; ++a) {
      const int i = members[a];
      for (int k = 0; k <= K; ++k) {
        out.xs[k].segment<kNx>(kNx * i) = s.xs[k].segment<kNx>(kNx * a);
      }
      for (int k = 0; k < K; ++k) {
        out.us[k].segment<kNu>(kNu * i) = s.us[k].segment<kNu>(kNu * a);
      }
      out.cost(i) = s.cost(a);
      // player i's value model lives on its group's states only
      for (int b = 0; b < m; ++b) {
        for (int b2 = 0; b2 < m; ++b2) {
          const int j = members[b], j2 = members[b2];
          out.Z0[i].block<kNx, kNx>(kNx * j, kNx * j2) = s.Z0[a].block<kNx, kNx>(kNx * b, kNx * b2);
          out.Z1[i].block<kNx, kNx>(kNx * j, kNx * j2) = s.Z1[a].block<kNx, kNx>(kNx * b, kNx * b2);
        }
        out.zeta0[i].segment<kNx>(kNx * members[b]) = s.zeta0[a].segment<kNx>(kNx * b);
        out.zeta1[i].segment<kNx>(kNx * members[b]) = s.zeta1[a].segment<kNx>(kNx * b);
      }
    }
    out.social_cost += s.social_cost;
  }
  results_[c] = &installed_[c];
  have_[c] = 1;
}

void SubgameSet::install(int c, SubgameSolution s) {
  installed_[c] = std::move(s);
  results_[c] = &installed_[c];
  have_[c] = 1;
}

int SubgameSet::missing() const {
  return static_cast<int>(std::count(have_.begin(), have_.end(), 0));
}

bool SubgameSet::all_ok() const {
  for (int c = 0; c < num_combos(); ++c) {
    if (!have_[c] || !results_[c] || !results_[c]->ok) return false;
  }
  return true;
}

std::string SubgameSet::failures() const {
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

}  // namespace og
