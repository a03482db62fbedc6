// Scenario: everything that defines an episode, loaded from a YAML file
// (deploy/scenarios/*.yaml). Nothing of the toll station lives in C++.
//
// A scenario only aggregates: each setting is defined next to the concept it
// configures (model/vehicle.hpp, model/road.hpp, cost/cost_config.hpp,
// game/solver_config.hpp, opinion/ginod_config.hpp,
// planning/planner_config.hpp), each with its one field list
// (util/fields.hpp), which the loader, the digest and the reference
// (`og_sim --scenario-reference`) all walk.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "cost/cost_config.hpp"
#include "game/solver_config.hpp"
#include "model/road.hpp"
#include "model/vehicle.hpp"
#include "opinion/ginod_config.hpp"
#include "planning/planner_config.hpp"

namespace og {

inline constexpr int kMaxVehicles = 64;  // the IDL's world state holds 64
inline constexpr int kMaxOptions = 16;   // the IDL's opinion sequences hold 16
// subgames of a step (the product of the option counts), or with interaction
// groups the games of a group
inline constexpr int kMaxCombinations = 256;
inline constexpr int kMaxSteps = 100000;
// The largest scenario file (or text) the loader parses: 1 MiB, over a
// hundred times the largest shipped scenario (7.4 KB). A larger one is
// refused by its size before a byte of it is parsed.
inline constexpr std::size_t kMaxScenarioBytes = std::size_t{1} << 20;

// One option of one player: go through booth `booth` (0-based) with weight w.
struct OptionSpec {
  int booth = 0;
  double weight = 0.0;

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v({"booth", "the booth, numbered from 1 in geometry.booth_y's order",
       between(0, kMaxBooths - 1), kRequired | kOneBased},
      s.booth);
    v({"weight", "lane weight w (see costs.lane_form for which way it points)", non_negative(1e6),
       kRequired},
      s.weight);
  }
};

struct VehicleSpec {
  std::string name;
  VehState x0 = VehState::Zero();
  std::vector<OptionSpec> options;  // M_i entries
  std::vector<double> z0;           // initial opinion, M_i entries
  Policy policy = Policy::L0;
  VehicleParams dynamics;  // the top-level `vehicle` unless overridden

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v({"name", "the car's name (default car<K>)", between(1, 64), kIdentifier}, s.name);
    v({"x0", "initial state px, py, phi, v", magnitude(kMaxCoordinate), kRequired}, s.x0);
    v.list({"options", "the booths this car may take", between(1, kMaxOptions), kRequired},
           s.options, [](OptionSpec&, std::size_t) {});
    v({"z0", "initial opinion, one entry per option", between(1, kMaxOptions), kRequired}, s.z0);
    v({"policy", "L0 or L1 QMDP", {}, kRequired}, s.policy);
    v({"dynamics", "this car's wheelbase and control box (default: the top-level vehicle)"},
      s.dynamics);
  }
};

struct Scenario {
  std::string name;
  std::string description;
  double dt = 0.2;
  int steps = 130;
  double collision_distance = 2.5;  // two cars closer than this collide
  VehicleParams vehicle;            // the default dynamics of every vehicle
  Geometry geometry;
  CostConfig costs;
  std::vector<VehicleSpec> vehicles;
  SolverConfig solver;
  GinodConfig ginod;
  ModelOptions options;
  SymmetryBreaking symmetry;
  PlannerConfig planner;

  int num_vehicles() const { return static_cast<int>(vehicles.size()); }
  // Every vehicle's dynamics, in order.
  std::vector<VehicleParams> dynamics() const {
    std::vector<VehicleParams> out;
    for (const VehicleSpec& v : vehicles) out.push_back(v.dynamics);
    return out;
  }

  template <class Self, class V>
  static void fields(Self& s, V& v) {
    v({"name", "the scenario's name", between(1, 64), kRequired | kIdentifier}, s.name);
    v({"description", "free text", between(0, 4096)}, s.description);
    v({"dt", "time step of the world, the games and the planners (s)", positive(1.0), kRequired},
      s.dt);
    v({"steps", "episode length in steps", between(1, kMaxSteps), kRequired}, s.steps);
    v({"collision_distance", "two cars closer than this (m) collide", non_negative(100.0)},
      s.collision_distance);
    v({"vehicle", "the default dynamics of every vehicle (each may override it: dynamics)"},
      s.vehicle);
    v({"geometry", "road and toll station", {}, kRequired}, s.geometry);
    v({"costs", "stage cost weights", {}, kRequired}, s.costs);
    v.list({"vehicles", "the cars, in order", between(1, kMaxVehicles), kRequired}, s.vehicles,
           [&s](VehicleSpec& e, std::size_t i) {
             e.name = "car" + std::to_string(i + 1);
             e.dynamics = s.vehicle;
           });
    v({"solver", "iLQ game solver"}, s.solver);
    v({"ginod", "opinion dynamics"}, s.ginod);
    v({"options", "model options: the authors' departures from the textbook mathematics"},
      s.options);
    v({"symmetry", "explicit, seeded symmetry breaking of z0"}, s.symmetry);
    v({"planner", "QMDP planners and the safe control"}, s.planner);
  }
};

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parse and validate. Throws ScenarioError naming the offending field
// (e.g. "vehicles[1].z0: expected 2 entries (one per option), got 3"), or
// the file and its size when it holds more than kMaxScenarioBytes.
Scenario load_scenario_file(const std::string& path);
Scenario load_scenario_string(const std::string& yaml_text, const std::string& origin = "<string>");

// The checks across sections, for a scenario built in code (the loader runs
// them too). Throws ScenarioError naming the field.
void validate_scenario(const Scenario& s);

// A stable digest of the parsed scenario (hex), so processes can check they
// run the same episode.
std::string scenario_digest(const Scenario& s);

// The canonical serialisation the digest is taken of: one "field=value" line
// per field of the field lists, doubles printed with %.17g. Handy to diff
// when two digests disagree.
std::string scenario_canonical_text(const Scenario& s);

// Every key of a scenario file with its default, bound and meaning, as
// commented YAML (from the same field lists).
std::string scenario_reference();

std::string to_string(Policy p);
Policy policy_from_string(const std::string& s);  // "L0"/"L1", throws otherwise

}  // namespace og
