// this file instantiates the block LQ step of every fixed player count
// (the other files that include lq_block.hpp use these)
#define OG_LQ_BLOCK_INSTANTIATE
#include "game/ilq_solver.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "cost/stage_cost.hpp"
#include "game/lq_block.hpp"
#include "game/lq_game.hpp"

namespace og {

struct IlqSolver::Engine {
  virtual ~Engine() = default;
  virtual const SubgameSolution& solve(const JointState& x0, const SubgameSolution* warm) = 0;
  virtual int num_players() const = 0;
};

namespace {

// A stand-in for BlockLqGame where the player count is not fixed.
struct NoBlockLqGame {
  struct Stage {};
  struct Workspace {};
};

// NP players with fixed-size Eigen types for NP <= 5 (Eigen::Dynamic beyond).
// All buffers are sized in the constructor; solve() allocates nothing.
template <int NP>
class Engine final : public IlqSolver::Engine {
  static constexpr int NX = dim_mul(kNx, NP);
  using Lq = LqGame<NX, kNu, NP>;
  using VecX = typename Lq::VecX;
  using MatX = typename Lq::MatX;
  using VecUJ = typename Lq::VecY;  // joint control (kNu per player)
  // With a fixed player count the LQ step keeps only the vehicles' blocks of
  // the dynamics Jacobians (the same bits as the dense step, lq_block.hpp).
  static constexpr bool kBlock = NP != Eigen::Dynamic;
  // (for NP = 1 both branches read 1: not a cloned branch)
  // NOLINTNEXTLINE(bugprone-branch-clone)
  using Blk = std::conditional_t<kBlock, BlockLqGame<kBlock ? NP : 1>, NoBlockLqGame>;

 public:
  Engine(const IlqSettings& s, std::vector<PlayerCost> costs)
      : set_(s), costs_(std::move(costs)), np_(static_cast<int>(costs_.size())), nx_(kNx * np_),
        K_(s.solver.horizon), ws_(kBlock ? 0 : nx_, kBlock ? 0 : np_) {
    if (static_cast<int>(set_.vehicles.size()) != np_) {
      throw std::invalid_argument("IlqSolver: " + std::to_string(np_) + " player costs but " +
                                  std::to_string(set_.vehicles.size()) + " vehicle models");
    }
    for (const PlayerCost& c : costs_) flat_.emplace_back(c);
    if constexpr (kBlock) {
      bstages_.resize(K_);
    } else {
      stages_.resize(K_);
      for (auto& st : stages_) Lq::resize_stage(st, nx_, np_);
    }
    sols_.resize(K_);
    for (auto& so : sols_) Lq::resize_solution(so, nx_, np_);
    op_.init(nx_, np_, K_);
    cand_.init(nx_, np_, K_);
    best_cand_.init(nx_, np_, K_);
    out_.xs.assign(K_ + 1, JointState::Zero(nx_));
    out_.us.assign(K_, JointControl::Zero(kNu * np_));
    out_.cost = Eigen::VectorXd::Zero(np_);
    out_.Z0.assign(np_, Eigen::MatrixXd::Zero(nx_, nx_));
    out_.Z1 = out_.Z0;
    out_.zeta0.assign(np_, Eigen::VectorXd::Zero(nx_));
    out_.zeta1 = out_.zeta0;
  }

  int num_players() const override { return np_; }

  const SubgameSolution& solve(const JointState& x0, const SubgameSolution* warm) override {
    // First operating point: zero controls (cold) or the previous plan shifted
    // (read before out_ is reset: `warm` may be this solver's own last result).
    const bool use_warm =
        set_.solver.warm_start && warm && warm->ok && static_cast<int>(warm->us.size()) == K_;
    for (int k = 0; k < K_; ++k) {
      for (int i = 0; i < np_; ++i) {
        VehControl u = VehControl::Zero();
        if (use_warm) u = warm->us[std::min(k + 1, K_ - 1)].segment<kNu>(kNu * i);
        op_.u[k].template segment<kNu>(kNu * i) = set_.vehicles[i].clip(u);
      }
    }
    out_.ok = false;
    out_.error.clear();
    out_.iterations = 0;
    const VecX x0f = x0;  // NOLINT(performance-unnecessary-copy-initialization): to the fixed size
    if (!x0f.allFinite()) return fail("initial state is not finite");
    for (auto& so : sols_) {
      for (int i = 0; i < np_; ++i) {
        so.P[i].setZero();
        so.alpha[i].setZero();
      }
    }
    rollout(x0f, 0.0, op_, op_);  // P = alpha = 0: plain rollout of op_.u
    if (!std::isfinite(op_.social)) return fail("initial rollout is not finite");

    double best_social = std::numeric_limits<double>::infinity();
    double prev_social = op_.social;
    for (int it = 0; it < set_.solver.iterations; ++it) {
      linearise();
      LqStatus lq;
      if constexpr (kBlock) {
        lq = Blk::solve(bstages_, sols_, set_.keep_control_gradient, bws_);
      } else {
        lq = Lq::solve(stages_, sols_, set_.keep_control_gradient, ws_);
      }
      if (!lq) {
        if (std::isfinite(best_social)) break;  // keep the best point found so far
        std::snprintf(lq_error_, sizeof lq_error_,
                      "LQ game step of iteration %d: stage %d: %s (rcond %.3g)", it + 1, lq.stage,
                      lq.what, lq.rcond);
        return fail(lq_error_);
      }
      // line search over the step scalings: the lowest social cost wins
      best_cand_.social = std::numeric_limits<double>::infinity();
      for (double s : set_.solver.step_scalings) {
        rollout(x0f, s, op_, cand_);
        if (cand_.social < best_cand_.social) std::swap(cand_, best_cand_);
      }
      if (!std::isfinite(best_cand_.social)) {
        if (std::isfinite(best_social)) break;
        return fail("every line-search rollout diverged");
      }
      std::swap(op_, best_cand_);
      out_.iterations = it + 1;
      if (op_.social < best_social) {
        best_social = op_.social;
        store(op_);
      }
      if (set_.solver.stop_tolerance > 0.0 &&
          std::abs(op_.social - prev_social) <=
              set_.solver.stop_tolerance * std::max(1.0, std::abs(prev_social))) {
        break;
      }
      prev_social = op_.social;
    }
    if (!std::isfinite(best_social)) return fail("no iteration produced a finite plan");
    out_.ok = true;
    return out_;
  }

 private:
  struct Trajectory {
    std::vector<VecX> x;   // K + 1
    std::vector<VecUJ> u;  // K joint controls
    // per step, per vehicle: cos(phi), sin(phi), tan(delta) of the step
    // (joint_step keeps them), reused by the linearisation about it
    std::vector<Eigen::Matrix<double, 3, NP>> trig;
    // per step k and player i (k * np + i): the exponentials of i's stage
    // cost at (x_k, u_k) (StageCost::value keeps them), reused by the
    // quadratisation about it
    std::vector<StageCost::Kept> kept;
    Eigen::VectorXd cost;
    double social = 0.0;
    void init(int nx, int np, int K) {
      x.assign(K + 1, VecX::Zero(nx));
      u.assign(K, VecUJ::Zero(kNu * np));
      trig.assign(K, Eigen::Matrix<double, 3, NP>::Zero(3, np));
      kept.assign(static_cast<std::size_t>(K) * np, StageCost::Kept{});
      cost = Eigen::VectorXd::Zero(np);
    }
  };

  const SubgameSolution& fail(const char* why) {
    out_.ok = false;
    out_.error = why;
    return out_;
  }

  // Rolls the strategies about `ref` out from x0 with step scaling s.
  void rollout(const VecX& x0, double s, const Trajectory& ref, Trajectory& t) {
    t.x[0] = x0;
    t.cost.setZero();
    for (int k = 0; k < K_; ++k) {
      dx_ = t.x[k] - ref.x[k];
      for (int i = 0; i < np_; ++i) {
        VehControl u = ref.u[k].template segment<kNu>(kNu * i);
        u.noalias() -= sols_[k].P[i] * dx_;
        u -= s * sols_[k].alpha[i];
        t.u[k].template segment<kNu>(kNu * i) =
            set_.vehicles[i].clip(u, t.x[k].template segment<kNx>(kNx * i), set_.dt);
      }
      for (int i = 0; i < np_; ++i) {
        t.cost(i) += flat_[i].value(t.x[k], VehControl(t.u[k].template segment<kNu>(kNu * i)), i,
                                    t.kept[k * np_ + i].data());
      }
      joint_step(set_.vehicles, t.x[k], t.u[k], set_.dt, t.x[k + 1], t.trig[k]);
    }
    t.social = t.cost.sum();
    if (!std::isfinite(t.social) || !t.x[K_].allFinite()) {
      t.social = std::numeric_limits<double>::infinity();
    }
  }

  // Linear dynamics and quadratic costs about the operating point op_.
  void linearise() {
    if constexpr (kBlock) {
      for (int k = 0; k < K_; ++k) {
        auto& st = bstages_[k];
        for (int i = 0; i < np_; ++i) {
          const VehControl ui = op_.u[k].template segment<kNu>(kNu * i);
          vehicle_step_jacobians(set_.vehicles[i], op_.x[k].template segment<kNx>(kNx * i), ui,
                                 set_.dt, trig_column(op_.trig[k], i), st.A[i], st.B[i]);
          flat_[i].quadratise(op_.x[k], ui, i, st.l[i], st.Q[i], st.r[i], st.R[i],
                              op_.kept[k * np_ + i].data());
        }
      }
    } else {
      for (int k = 0; k < K_; ++k) {
        auto& st = stages_[k];
        st.A.setZero();
        for (int i = 0; i < np_; ++i) {
          const VehControl ui = op_.u[k].template segment<kNu>(kNu * i);
          vehicle_step_jacobians(set_.vehicles[i], op_.x[k].template segment<kNx>(kNx * i), ui,
                                 set_.dt, trig_column(op_.trig[k], i), Ablk_, Bblk_);
          st.A.template block<kNx, kNx>(kNx * i, kNx * i) = Ablk_;
          st.B[i].setZero();
          st.B[i].template block<kNx, kNu>(kNx * i, 0) = Bblk_;
          flat_[i].quadratise(op_.x[k], ui, i, st.l[i], st.Q[i], st.r[i], st.R[i],
                              op_.kept[k * np_ + i].data());
        }
      }
    }
  }

  void store(const Trajectory& t) {
    for (int k = 0; k <= K_; ++k) out_.xs[k] = t.x[k];
    for (int k = 0; k < K_; ++k) out_.us[k] = t.u[k];
    out_.cost = t.cost;
    out_.social_cost = t.social;
    for (int i = 0; i < np_; ++i) {
      out_.Z0[i] = sols_[0].Z[i];
      out_.zeta0[i] = sols_[0].zeta[i];
      out_.Z1[i] = sols_[K_ > 1 ? 1 : 0].Z[i];
      out_.zeta1[i] = sols_[K_ > 1 ? 1 : 0].zeta[i];
    }
  }

  IlqSettings set_;
  std::vector<PlayerCost> costs_;
  std::vector<StageCost> flat_;  // the same costs in flat form, for the loops
  int np_, nx_, K_;
  std::vector<typename Lq::Stage> stages_;    // dense LQ step (player count not fixed)
  std::vector<typename Blk::Stage> bstages_;  // block LQ step
  typename Blk::Workspace bws_;
  std::vector<typename Lq::Solution> sols_;
  typename Lq::Workspace ws_;
  Trajectory op_, cand_, best_cand_;
  VecX dx_{VecX::Zero(nx_)};
  VehA Ablk_;
  VehB Bblk_;
  SubgameSolution out_;
  char lq_error_[160] = "";
};

}  // namespace

template struct BlockLqGame<1>;
template struct BlockLqGame<2>;
template struct BlockLqGame<3>;
template struct BlockLqGame<4>;
template struct BlockLqGame<5>;

namespace {

std::unique_ptr<IlqSolver::Engine> make_engine(const IlqSettings& s, std::vector<PlayerCost> c) {
  switch (c.size()) {
    case 1: return std::make_unique<Engine<1>>(s, std::move(c));
    case 2: return std::make_unique<Engine<2>>(s, std::move(c));
    case 3: return std::make_unique<Engine<3>>(s, std::move(c));
    case 4: return std::make_unique<Engine<4>>(s, std::move(c));
    case 5: return std::make_unique<Engine<5>>(s, std::move(c));
    default: return std::make_unique<Engine<Eigen::Dynamic>>(s, std::move(c));
  }
}

}  // namespace

IlqSolver::IlqSolver(const IlqSettings& settings, std::vector<PlayerCost> costs)
    : engine_(make_engine(settings, std::move(costs))) {}
IlqSolver::~IlqSolver() = default;
IlqSolver::IlqSolver(IlqSolver&&) noexcept = default;
IlqSolver& IlqSolver::operator=(IlqSolver&&) noexcept = default;

const SubgameSolution& IlqSolver::solve(const JointState& x0, const SubgameSolution* warm) {
  return engine_->solve(x0, warm);
}
int IlqSolver::num_players() const { return engine_->num_players(); }

}  // namespace og
