#include "episode/problem.hpp"

#include "util/rng.hpp"

namespace og {

OptionLayout option_layout(const Scenario& s) {
  std::vector<int> m;
  for (const VehicleSpec& v : s.vehicles) m.push_back(static_cast<int>(v.options.size()));
  return OptionLayout(std::move(m));
}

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
  return g;
}

QmdpSettings qmdp_settings(const Scenario& s) {
  std::vector<std::vector<double>> lanes;
  for (const VehicleSpec& v : s.vehicles) {
    std::vector<double> y;
    for (const OptionSpec& o : v.options) y.push_back(s.geometry.booth_y.at(o.booth));
    lanes.push_back(std::move(y));
  }
  return QmdpSettings{s.planner,
                      s.options,
                      s.ginod,
                      s.dynamics(),
                      s.dt,
                      s.geometry.all_circles(),
                      s.geometry.road_y_min,
                      s.geometry.road_y_max,
                      s.geometry.station_x_min,
                      std::move(lanes)};
}

PlanningProblem planning_problem(const Scenario& s) {
  return PlanningProblem{game_spec(s), qmdp_settings(s)};
}

JointState initial_state(const Scenario& s) {
  JointState x(kNx * s.num_vehicles());
  for (int i = 0; i < s.num_vehicles(); ++i) x.segment<kNx>(kNx * i) = s.vehicles[i].x0;
  if (s.symmetry.start_sigma > 0.0) {
    // a stream of its own (the golden-ratio increment of splitmix64 apart from
    // the opinions' one), so the z0 draws do not depend on start_sigma
    PortableNormal normal(s.symmetry.seed + 0x9E3779B97F4A7C15ull);
    for (int i = 0; i < s.num_vehicles(); ++i) {
      x(kNx * i + PX) += s.symmetry.start_sigma * normal();
      x(kNx * i + PY) += s.symmetry.start_sigma * normal();
    }
  }
  return x;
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
