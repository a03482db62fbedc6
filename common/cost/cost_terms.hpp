// The stage-cost terms of model.md section 3, each with its analytic gradient
// and Hessian. A term is unweighted; PlayerCost holds the weights.
//
// Every term sees the joint state x (4N) and the control u of the player
// whose cost it is (`self`); the players' costs do not depend on the other
// players' controls, so there are no cross-control terms.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "cost/term_math.hpp"
#include "model/road.hpp"
#include "model/vehicle.hpp"

namespace og {

using Mat2 = Eigen::Matrix2d;
using XRef = Eigen::Ref<const Eigen::VectorXd>;

// Where a quadratisation accumulates: gradient and Hessian in the joint state
// and in the own control.
struct QuadRefs {
  Eigen::Ref<Eigen::VectorXd> lx;
  Eigen::Ref<Eigen::MatrixXd> lxx;
  VehControl& lu;
  Mat2& luu;
};

// A term's kind and constants, for the flat StageCost (stage_cost.hpp) that
// evaluates the same arithmetic (term_math.hpp) without virtual calls.
struct TermSpec {
  enum class Kind { Square, ExpBarrier, ControlBox, LaneReward, Proximity, Obstacles };
  Kind kind = Kind::Square;
  bool from_state = true;   // scalar terms: a state entry (else a control entry)
  int index = 0;            // scalar terms: which entry
  double gate_px = -1e300;  // scalar terms: active once px >= gate_px
  // Square: a = ref; ExpBarrier: a = limit, below; ControlBox: a = lo, b = hi,
  // c = q1, d = q2; LaneReward: a = ref, b = width; Proximity: a = d_prox, b = cap
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;
  bool below = false;
  const std::vector<Circle>* circles = nullptr;  // Obstacles (owned by the term)
};

class CostTerm {
 public:
  virtual ~CostTerm() = default;
  // The flat description of this term; a term without one makes StageCost
  // fall back to the virtual calls.
  virtual bool spec(TermSpec&) const { return false; }
  virtual std::string name() const = 0;
  virtual double value(const XRef& x, const VehControl& u, int self) const = 0;
  // Adds w * gradient and w * Hessian into q and returns the unweighted value.
  virtual double accumulate(const XRef& x, const VehControl& u, int self, double w,
                            QuadRefs& q) const = 0;
};

// A term that is a function of one entry of the player's own state or control,
// optionally switched on only once px >= gate_px (the gate itself carries no
// derivative, as in the authors' lane cost).
class ScalarTerm : public CostTerm {
 public:
  enum class Source { State, Control };
  ScalarTerm(std::string name, Source src, int index, double gate_px = -1e300)
      : name_(std::move(name)), src_(src), index_(index), gate_px_(gate_px) {}
  std::string name() const override { return name_; }
  double value(const XRef& x, const VehControl& u, int self) const override;
  double accumulate(const XRef& x, const VehControl& u, int self, double w,
                    QuadRefs& q) const override;
  virtual Scalar3 eval(double s) const = 0;

 protected:
  TermSpec scalar_spec(TermSpec::Kind kind) const {
    TermSpec t;
    t.kind = kind;
    t.from_state = src_ == Source::State;
    t.index = index_;
    t.gate_px = gate_px_;
    return t;
  }

 private:
  bool active(const XRef& x, int self) const { return x(kNx * self + PX) >= gate_px_; }
  double arg(const XRef& x, const VehControl& u, int self) const {
    return src_ == Source::State ? x(kNx * self + index_) : u(index_);
  }
  std::string name_;
  Source src_;
  int index_;
  double gate_px_;
};

// (s - ref)^2: heading (ref 0), speed tracking, lane tracking, a^2, delta^2.
class SquareTerm : public ScalarTerm {
 public:
  SquareTerm(std::string name, Source src, int index, double ref, double gate_px = -1e300)
      : ScalarTerm(std::move(name), src, index, gate_px), ref_(ref) {}
  Scalar3 eval(double s) const override;
  bool spec(TermSpec& t) const override {
    t = scalar_spec(TermSpec::Kind::Square);
    t.a = ref_;
    return true;
  }

 private:
  double ref_;
};

// exp((s - limit)^2) while s is beyond `limit` (below it if `below`), else 0:
// the soft road edges and the minimum speed.
class ExpBarrierTerm : public ScalarTerm {
 public:
  ExpBarrierTerm(std::string name, Source src, int index, double limit, bool below)
      : ScalarTerm(std::move(name), src, index), limit_(limit), below_(below) {}
  Scalar3 eval(double s) const override;
  bool spec(TermSpec& t) const override {
    t = scalar_spec(TermSpec::Kind::ExpBarrier);
    t.a = limit_;
    t.below = below_;
    return true;
  }

 private:
  double limit_;
  bool below_;
};

// q1 (exp(q2 (s - hi)) - 1) + q1 (exp(q2 (lo - s)) - 1): the soft control box.
class ControlBoxBarrierTerm : public ScalarTerm {
 public:
  ControlBoxBarrierTerm(std::string name, int index, double lo, double hi, double q1, double q2)
      : ScalarTerm(std::move(name), Source::Control, index), lo_(lo), hi_(hi), q1_(q1), q2_(q2),
        span_(term_math::box_span(lo, hi, q2)) {}
  Scalar3 eval(double s) const override;
  bool spec(TermSpec& t) const override {
    t = scalar_spec(TermSpec::Kind::ControlBox);
    t.a = lo_, t.b = hi_, t.c = q1_, t.d = q2_;
    return true;
  }

 private:
  double lo_, hi_, q1_, q2_, span_;
};

// -exp(-((py - ref) / width)^2) once px >= gate: a smooth form of the
// paper's target-region reward -1[x in T].
class LaneRewardTerm : public ScalarTerm {
 public:
  LaneRewardTerm(std::string name, double ref, double width, double gate_px)
      : ScalarTerm(std::move(name), Source::State, PY, gate_px), ref_(ref), width_(width) {}
  Scalar3 eval(double s) const override;
  bool spec(TermSpec& t) const override {
    t = scalar_spec(TermSpec::Kind::LaneReward);
    t.a = ref_, t.b = width_;
    return true;
  }

 private:
  double ref_, width_;
};

// Sum over the other cars j of both ordered pairs (i,j), (j,i):
// 2 min(exp(min(d_ij - d_prox, 0)^2), cap).
class ProximityTerm : public CostTerm {
 public:
  ProximityTerm(double d_prox, double cap) : d_prox_(d_prox), cap_(cap) {}
  std::string name() const override { return "proximity"; }
  double value(const XRef& x, const VehControl& u, int self) const override;
  double accumulate(const XRef& x, const VehControl& u, int self, double w,
                    QuadRefs& q) const override;
  bool spec(TermSpec& t) const override {
    t = TermSpec{};
    t.kind = TermSpec::Kind::Proximity;
    t.a = d_prox_, t.b = cap_;
    return true;
  }

 private:
  double d_prox_, cap_;
};

// Sum over the station circles of exp(min(dist - r, 0)^2).
class ObstacleTerm : public CostTerm {
 public:
  explicit ObstacleTerm(std::vector<Circle> circles) : circles_(std::move(circles)) {}
  std::string name() const override { return "obstacles"; }
  double value(const XRef& x, const VehControl& u, int self) const override;
  double accumulate(const XRef& x, const VehControl& u, int self, double w,
                    QuadRefs& q) const override;
  bool spec(TermSpec& t) const override {
    t = TermSpec{};
    t.kind = TermSpec::Kind::Obstacles;
    t.circles = &circles_;
    return true;
  }

 private:
  std::vector<Circle> circles_;
};

}  // namespace og
