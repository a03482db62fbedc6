#include "episode/shared_solving.hpp"

#include <cmath>

#include "util/text.hpp"

namespace og {

int solver_of(int subgame, const std::vector<int>& sharers) {
  if (sharers.empty() || subgame < 0) return -1;
  return sharers[static_cast<std::size_t>(subgame) % sharers.size()];
}

std::vector<int> share_of(int vehicle, const std::vector<int>& sharers, int subgames) {
  std::vector<int> mine;
  for (int c = 0; c < subgames; ++c) {
    if (solver_of(c, sharers) == vehicle) mine.push_back(c);
  }
  return mine;
}

namespace {

// The protocol's sizes for a game of n players and horizon K.
struct Sizes {
  int n, nx, K;
  // multiplied in std::size_t, not in int and then widened
  std::size_t xs() const { return sz(K + 1) * sz(nx); }
  std::size_t us() const { return sz(K) * sz(kNu) * sz(n); }
  std::size_t Z() const { return sz(n) * sz(nx) * sz(nx); }
  std::size_t zeta() const { return sz(n) * sz(nx); }
  static std::size_t sz(int v) { return static_cast<std::size_t>(v); }
};

Sizes sizes_of(const OptionLayout& layout, int horizon) {
  const int n = layout.num_players();
  return {n, kNx * n, horizon};
}

template <class M>
void append(std::vector<double>& out, const M& m) {
  out.insert(out.end(), m.data(), m.data() + m.size());
}

bool all_finite(const std::vector<double>& v) {
  for (const double d : v) {
    if (!std::isfinite(d)) return false;
  }
  return true;
}

}  // namespace

std::optional<std::string> cannot_share(const OptionLayout& layout, const SolverConfig& solver) {
  if (solver.max_players > 0) {
    return "the games are those of interaction groups (solver.max_players " +
           std::to_string(solver.max_players) + "), which each agent solves itself";
  }
  const int horizon = solver.horizon;
  const Sizes z = sizes_of(layout, horizon);
  if (z.n > kMaxSharedPlayers) {
    return "the game has " + std::to_string(z.n) +
           " players; shared solving carries games of "
           "at most " +
           std::to_string(kMaxSharedPlayers);
  }
  const std::size_t big = std::max({z.xs(), z.us(), z.Z()});
  if (big > static_cast<std::size_t>(kMaxSolutionDoubles) ||
      z.zeta() > static_cast<std::size_t>(kMaxSolutionZeta)) {
    return "a solution of this game (horizon " + std::to_string(horizon) +
           ") is larger than the protocol's bounds";
  }
  return std::nullopt;
}

SolutionMsg encode_solution(const SubgameSolution& s, const OptionLayout& layout, int c) {
  SolutionMsg m;
  m.subgame = c;
  for (const int l : layout.combo(c)) m.options.push_back(l + 1);
  m.ok = s.ok;
  // one line, cut to the IDL's bound: what solution_problem() accepts
  m.error = printable(s.error, static_cast<std::size_t>(kMaxSolutionError));
  m.iterations = s.iterations;
  m.horizon = static_cast<int>(s.us.size());
  if (!s.ok) return m;  // a failed solve: no plan (a receiver fails the same way)
  for (const auto& x : s.xs) append(m.xs, x);
  for (const auto& u : s.us) append(m.us, u);
  append(m.cost, s.cost);
  m.social_cost = s.social_cost;
  for (const auto& Z : s.Z0) append(m.Z0, Z);
  for (const auto& Z : s.Z1) append(m.Z1, Z);
  for (const auto& z : s.zeta0) append(m.zeta0, z);
  for (const auto& z : s.zeta1) append(m.zeta1, z);
  return m;
}

DecodedSolution decode_solution(const SolutionMsg& m, const OptionLayout& layout, int horizon) {
  DecodedSolution out;
  auto refuse = [&](std::string why) {
    out.refused = "subgame solution " + std::to_string(m.subgame) + ": " + std::move(why);
    return out;
  };
  if (m.subgame < 0 || m.subgame >= layout.num_combos()) {
    return refuse("no such subgame (the game has " + std::to_string(layout.num_combos()) + ")");
  }
  const std::vector<int>& combo = layout.combo(m.subgame);
  bool same = m.options.size() == combo.size();
  for (std::size_t i = 0; same && i < combo.size(); ++i) same = m.options[i] == combo[i] + 1;
  if (!same) return refuse("its options are not those of this subgame");
  if (m.horizon != horizon) {
    return refuse("horizon " + std::to_string(m.horizon) + ", the scenario's is " +
                  std::to_string(horizon));
  }
  const Sizes z = sizes_of(layout, horizon);
  SubgameSolution s;
  s.ok = m.ok;
  s.error = m.error;
  s.iterations = m.iterations;
  if (!m.ok) {
    // a failed solve carries no plan; the receiver fails the same way
    if (s.error.empty()) s.error = "failed at the agent that solved it";
    out.solution = std::move(s);
    return out;
  }
  if (m.xs.size() != z.xs() || m.us.size() != z.us() ||
      m.cost.size() != static_cast<std::size_t>(z.n) || m.Z0.size() != z.Z() ||
      m.Z1.size() != z.Z() || m.zeta0.size() != z.zeta() || m.zeta1.size() != z.zeta()) {
    return refuse("its sizes are not those of a " + std::to_string(z.n) +
                  "-player game of horizon " + std::to_string(horizon));
  }
  for (const auto* v : {&m.xs, &m.us, &m.cost, &m.Z0, &m.Z1, &m.zeta0, &m.zeta1}) {
    if (!all_finite(*v)) return refuse("a number in it is not finite");
  }
  if (!std::isfinite(m.social_cost) || m.iterations < 0)
    return refuse("a bad social cost or count");
  const int nu = kNu * z.n;
  s.xs.reserve(horizon + 1);
  for (int k = 0; k <= horizon; ++k) {
    s.xs.push_back(Eigen::Map<const Eigen::VectorXd>(m.xs.data() + k * z.nx, z.nx));
  }
  s.us.reserve(horizon);
  for (int k = 0; k < horizon; ++k) {
    s.us.push_back(Eigen::Map<const Eigen::VectorXd>(m.us.data() + k * nu, nu));
  }
  s.cost = Eigen::Map<const Eigen::VectorXd>(m.cost.data(), z.n);
  s.social_cost = m.social_cost;
  const int nz = z.nx * z.nx;
  for (int i = 0; i < z.n; ++i) {
    s.Z0.push_back(Eigen::Map<const Eigen::MatrixXd>(m.Z0.data() + i * nz, z.nx, z.nx));
    s.Z1.push_back(Eigen::Map<const Eigen::MatrixXd>(m.Z1.data() + i * nz, z.nx, z.nx));
    s.zeta0.push_back(Eigen::Map<const Eigen::VectorXd>(m.zeta0.data() + i * z.nx, z.nx));
    s.zeta1.push_back(Eigen::Map<const Eigen::VectorXd>(m.zeta1.data() + i * z.nx, z.nx));
  }
  out.solution = std::move(s);
  return out;
}

}  // namespace og
