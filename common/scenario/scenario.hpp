// Scenario: everything that defines an episode, loaded from a YAML file
// (deploy/scenarios/*.yaml). Nothing of the toll station lives in C++: the
// geometry, the cost weights, the initial states and opinions, the policies
// and every solver and model option come from here.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "model/vehicle.hpp"

namespace og {

struct Circle {
  double cx = 0.0;
  double cy = 0.0;
  double radius = 0.0;
};

// The road and the toll station (model.md section 2).
struct Geometry {
  double road_y_min = -1.5;  // soft lower road edge
  double road_y_max = 8.5;   // soft upper road edge
  std::vector<double> booth_y;    // lane centre of booth b (index 0 = "booth 1")
  std::vector<Circle> obstacles;  // the station body between the booths
  double station_x_min = 50.0;    // a car "crosses the station" while px is in
  double station_x_max = 80.0;    //   [station_x_min, station_x_max]
  double pass_x = 85.0;           // a car has got past the station once px > pass_x
  // A car "entered" a station circle when it came closer to the centre than
  // radius - obstacle_tolerance. The booth lanes lie on the circles' edges,
  // so a car tracking its lane within a few centimetres is not an entry.
  double obstacle_tolerance = 0.25;
};

// How the option-dependent part c_D of a player's cost is written.
//  tracking: w (py - y_booth)^2 once px >= px_lb (the authors' form; a LARGER
//            w makes that option MORE costly, i.e. less preferred)
//  reward:   -w exp(-((py - y_booth)/width)^2) once px >= px_lb (a smooth
//            version of the paper's -w 1[x in T]; a larger w is preferred)
enum class LaneCostForm { Tracking, Reward };

// Weights of the option-independent cost c_I (model.md section 3) and the
// constants inside its terms. All players share them.
struct CostConfig {
  double w_heading = 1.0;
  double w_speed = 1.0;
  double v_ref = 3.0;
  double w_road = 50.0;
  double w_min_speed = 50.0;
  double v_min = 2.0;
  double w_proximity = 150.0;
  double d_prox = 7.0;
  double proximity_cap = 1e5;
  double w_obstacle = 150.0;
  double w_steer = 10.0;
  double w_accel = 1.0;
  double w_barrier = 50.0;
  double barrier_q1 = 1.0;
  double barrier_q2 = 5.0;
  // option-dependent part
  LaneCostForm lane_form = LaneCostForm::Tracking;
  double px_lb = 30.0;
  double reward_width = 1.5;  // only for LaneCostForm::Reward
};

// One option of one player: go through booth `booth` (0-based) with weight w.
struct OptionSpec {
  int booth = 0;
  double weight = 0.0;
};

enum class Policy { L0, L1 };

struct VehicleSpec {
  std::string name;
  VehState x0 = VehState::Zero();
  std::vector<OptionSpec> options;  // M_i entries
  std::vector<double> z0;           // initial opinion, M_i entries
  Policy policy = Policy::L0;
};

// iLQ feedback-Nash solver (model.md section 4).
struct SolverConfig {
  int horizon = 15;                  // stages of the subgame
  int iterations = 36;               // maximum number of iLQ iterations
  std::vector<double> step_scalings{0.01, 0.5075, 1.005, 1.5025, 2.0};
  double stop_tolerance = 0.0;       // > 0: stop once the relative change of the
                                     //   social cost falls below it; 0: run all iterations
  bool warm_start = false;           // start from the previous step's solution
};

enum class GinodForm {
  Operational,  // the authors' row-standardised form (section 5, produced the figures)
  Paper         // eq. 10, Euler step about the neutral opinion (section 9.7 reading)
};

enum class PoiForm {
  Operational,  // softmax(standardise(v)) ratio, capped (authors)
  Paper         // eq. 11 with the raw subgame values, capped
};

// How the Level-1 planner predicts the opinions one step ahead.
enum class L1OpinionStep {
  Ginod,    // the same GiNOD step the agents actually use
  Lemma3    // the authors' L1 shortcut: Lemma 3's Gamma minus its mean (2 x 2 only)
};

// Model options: the named places where the authors' implementation departs
// from the textbook mathematics (model.md section 8). Defaults are textbook.
struct ModelOptions {
  bool keep_control_gradient = true;  // departure 2 off: LQ affine terms keep r_i
  bool value_half = true;             // departure 3 off: V = 1/2 e'Ze + zeta'e + c
  bool swap_nominal_index = false;    // departure 5 on: player 2's ubar from the swapped subgame
  L1OpinionStep l1_opinion_step = L1OpinionStep::Ginod;  // departure 6
};

struct GinodConfig {
  GinodForm form = GinodForm::Operational;
  PoiForm poi_form = PoiForm::Operational;
  int lookahead = 5;         // L: values compare x with xbar[L]
  double damping = 0.1;      // d
  double bias = 0.0;         // b
  double std_epsilon = 1e-5; // inside the standardisation sqrt(var + eps)
  double attention_decay = 0.5;  // m
  double attention_gain = 0.8;   // rho
  double lambda0 = 0.0;
  double poi_cap = 10.0;
  double poi_opinion_norm_cutoff = 10.0;  // PoI = 1 while ||z^i|| > this
  double formed_threshold = 0.9;          // opinion formed: max softmax > this
};

// Explicit symmetry breaking (model.md section 9.2): z0 += sigma * n, n a
// standard-normal vector drawn from a portable generator seeded with `seed`.
struct SymmetryBreaking {
  std::uint64_t seed = 0;
  double sigma = 0.0;  // 0 disables it
};

struct PlannerConfig {
  double w_a = 5.0;      // W = diag(w_a, w_delta)
  double w_delta = 5.0;
  int max_evaluations = 200;     // NLopt budget per solve
  double tolerance = 1e-10;      // NLopt relative x tolerance
  // documented safe control, used when a solve fails or returns non-finite
  // numbers: brake at fallback_accel and steer the heading back to zero
  double fallback_accel = -1.0;
  double fallback_heading_gain = 0.5;
};

struct Scenario {
  std::string name;
  std::string description;
  double dt = 0.2;
  int steps = 130;
  double collision_distance = 2.5;  // two cars closer than this collide
  VehicleParams vehicle;
  Geometry geometry;
  CostConfig costs;
  std::vector<VehicleSpec> vehicles;
  SolverConfig solver;
  GinodConfig ginod;
  ModelOptions options;
  SymmetryBreaking symmetry;
  PlannerConfig planner;

  int num_vehicles() const { return static_cast<int>(vehicles.size()); }
};

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parse and validate. Throws ScenarioError naming the offending field
// (e.g. "vehicles[1].options: 2 options but z0 has 3 entries").
Scenario load_scenario_file(const std::string& path);
Scenario load_scenario_string(const std::string& yaml_text, const std::string& origin = "<string>");

// A stable digest of the parsed scenario (hex), so processes can check they
// run the same episode.
std::string scenario_digest(const Scenario& s);

// The canonical serialisation the digest is taken of: one "field=value" line
// per field of the parsed scenario, doubles printed with %.17g. Handy to diff
// when two digests disagree.
std::string scenario_canonical_text(const Scenario& s);

std::string to_string(Policy p);
Policy policy_from_string(const std::string& s);  // "L0"/"L1", throws otherwise

}  // namespace og
