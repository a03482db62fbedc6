#include "episode/problem.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/road.hpp"
#include "planning/reachability.hpp"
#include "util/rng.hpp"

namespace og {

OptionLayout option_layout(const Scenario& s) {
  std::vector<int> m;
  for (const VehicleSpec& v : s.vehicles) m.push_back(static_cast<int>(v.options.size()));
  return OptionLayout(std::move(m));
}

namespace {

// each option's booth lane y, [vehicle][option]
std::vector<std::vector<double>> option_lanes(const Scenario& s) {
  std::vector<std::vector<double>> lanes;
  for (const VehicleSpec& v : s.vehicles) {
    std::vector<double> y;
    for (const OptionSpec& o : v.options) y.push_back(s.geometry.booth_y.at(o.booth));
    lanes.push_back(std::move(y));
  }
  return lanes;
}

}  // namespace

GameSpec game_spec(const Scenario& s) {
  GameSpec g;
  g.settings = IlqSettings{s.solver, s.dynamics(), s.dt, s.options.keep_control_gradient};
  for (const VehicleSpec& v : s.vehicles) {
    const TollCostInputs in{s.costs, s.geometry, v.dynamics, s.num_vehicles()};
    std::vector<PlayerCost> costs;
    for (const OptionSpec& o : v.options) {
      costs.push_back(make_player_cost(in, s.geometry.booth_y.at(o.booth), o.weight));
    }
    g.option_costs.push_back(std::move(costs));
  }
  if (s.planner.reach.games) {
    // planner.reachable_games: a car's games have the booths it can still reach
    g.options_at = [lanes = option_lanes(s), vehicles = s.dynamics(),
                    circles = s.geometry.all_circles(), reach = s.planner.reach,
                    dt = s.dt](int i, const VehState& xi) {
      return reachable_lanes(vehicles[i], xi, lanes[i], circles, reach, dt);
    };
  }
  return g;
}

QmdpSettings qmdp_settings(const Scenario& s) {
  return QmdpSettings{s.planner,
                      s.options,
                      s.ginod,
                      s.dynamics(),
                      s.dt,
                      s.geometry.all_circles(),
                      s.geometry.road_y_min,
                      s.geometry.road_y_max,
                      s.geometry.station_x_min,
                      option_lanes(s)};
}

PlanningProblem planning_problem(const Scenario& s) {
  return PlanningProblem{game_spec(s), qmdp_settings(s)};
}

namespace {

// The rules a start keeps: each car on the road, outside every station
// circle (`circles`: the geometry's), and each pair at least
// collision_distance apart (one flag per rule).
std::vector<bool> start_rules(const Scenario& s, const std::vector<Circle>& circles,
                              const JointState& x) {
  const Geometry& g = s.geometry;
  const int n = s.num_vehicles();
  std::vector<bool> ok;
  for (int i = 0; i < n; ++i) {
    const double px = x(kNx * i + PX), py = x(kNx * i + PY);
    ok.push_back(py >= g.road_y_min && py <= g.road_y_max);
    ok.push_back(circles_margin(circles, px, py, 0.0) >= 0.0);
    for (int j = i + 1; j < n; ++j) {
      ok.push_back(std::hypot(px - x(kNx * j + PX), py - x(kNx * j + PY)) >= s.collision_distance);
    }
  }
  return ok;
}

}  // namespace

JointState initial_state(const Scenario& s) {
  JointState written(kNx * s.num_vehicles());
  for (int i = 0; i < s.num_vehicles(); ++i) written.segment<kNx>(kNx * i) = s.vehicles[i].x0;
  if (!(s.symmetry.start_sigma > 0.0)) return written;
  // a stream of its own (the golden-ratio increment of splitmix64 apart from
  // the opinions' one), so the z0 draws do not depend on start_sigma. A draw
  // that breaks a rule the written start keeps (a car off the road or in a
  // circle, two cars closer than collision_distance) is drawn again from the
  // same stream, so the sampled starts are legal ones and still one per seed.
  PortableNormal normal(s.symmetry.seed + 0x9E3779B97F4A7C15ull);
  const std::vector<Circle> circles = s.geometry.all_circles();
  const std::vector<bool> kept = start_rules(s, circles, written);
  constexpr int kMaxDraws = 1000;
  for (int draw = 0; draw < kMaxDraws; ++draw) {
    JointState x = written;
    for (int i = 0; i < s.num_vehicles(); ++i) {
      x(kNx * i + PX) += s.symmetry.start_sigma * normal();
      x(kNx * i + PY) += s.symmetry.start_sigma * normal();
    }
    const std::vector<bool> ok = start_rules(s, circles, x);
    bool legal = true;
    for (std::size_t r = 0; r < ok.size(); ++r) legal = legal && (ok[r] || !kept[r]);
    if (legal) return x;
  }
  throw std::invalid_argument(
      "symmetry.start_sigma " + std::to_string(s.symmetry.start_sigma) + ": none of " +
      std::to_string(kMaxDraws) +
      " perturbed starts keeps the cars on the road, outside the station and collision_distance "
      "apart; use a smaller start_sigma");
}

Eigen::VectorXd initial_opinions(const Scenario& s) {
  const OptionLayout lay = option_layout(s);
  Eigen::VectorXd z(lay.total());
  PortableNormal normal(s.symmetry.seed);
  for (int i = 0; i < s.num_vehicles(); ++i) {
    for (int l = 0; l < lay.num_options(i); ++l) {
      const double n = normal();
      z(lay.offset(i) + l) = s.vehicles[i].z0[l] + s.symmetry.sigma * n;
    }
  }
  return z;
}

OpinionState initial_opinion_state(const Scenario& s) {
  OpinionState o;
  o.z = initial_opinions(s);
  o.zbar = o.z;  // z_{-1} = z_0
  o.lambda = Eigen::VectorXd::Constant(s.num_vehicles(), s.ginod.lambda0);
  return o;
}

}  // namespace og
