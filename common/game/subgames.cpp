#include "game/subgames.hpp"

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

SubgameSet::SubgameSet(const GameSpec& spec) : layout_(spec.layout()) {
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
  threads = std::clamp(threads, 1, num_combos());
  std::vector<std::exception_ptr> errors(threads);
  auto part = [&](int t) {
    try {
      for (int c = t; c < num_combos(); c += threads) solve(c, x);
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  if (threads == 1) {
    part(0);
  } else {
    // solve(c) touches subgame c's solver and slots only
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back(part, t);
    part(0);
    for (auto& th : pool) th.join();
  }
  for (const auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return all_ok();
}

void SubgameSet::begin_step() { std::fill(have_.begin(), have_.end(), 0); }

const SubgameSolution& SubgameSet::solve(int c, const JointState& x) {
  // the warm start is this subgame's last solution, whoever solved it
  results_[c] = &solvers_[c].solve(x, results_[c]);
  have_[c] = 1;
  return *results_[c];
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
