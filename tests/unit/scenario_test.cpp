// Scenario loading: the shipped scenarios carry model.md's values, malformed
// input is rejected with a message naming the field, and the digest depends
// on the parsed values only.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "scenario/scenario.hpp"

#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;
using test::scenario_path;

using ::testing::HasSubstr;

// The message of the ScenarioError thrown by loading `yaml`, or "" if none.
std::string load_error(const std::string& yaml, const std::string& origin = "test.yaml") {
  try {
    load_scenario_string(yaml, origin);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

// The same for a file.
std::string load_error_of_file(const std::string& path) {
  try {
    load_scenario_file(path);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "";
}

// A small valid scenario; tests edit copies of it.
const std::string kMinimal = R"(name: minimal
dt: 0.2
steps: 10
geometry:
  booth_y: [7.0, 0.0]
  obstacle_row: {x_start: 50, x_spacing: 3.5, x_end: 80, y: 3.5, radius: 3.5}
costs:
  d_prox: 7.0
  px_lb: 30.0
vehicles:
  - x0: [0, 5, 0, 3]
    options:
      - {booth: 1, weight: 15}
      - {booth: 2, weight: 15}
    z0: [0.01, -0.01]
    policy: L0
  - x0: [5, 2, 0, 3]
    options:
      - {booth: 1, weight: 15}
      - {booth: 2, weight: 15}
    z0: [-0.01, 0.01]
    policy: L1
)";

// kMinimal with the first occurrence of `from` replaced by `to`.
std::string edit(const std::string& from, const std::string& to) {
  std::string s = kMinimal;
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << "test bug: '" << from << "' not in kMinimal";
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

// ---------------------------------------------------------------------------
// Shipped scenarios

void expect_paper_common(const Scenario& s) {
  EXPECT_DOUBLE_EQ(s.dt, 0.2);
  EXPECT_EQ(s.steps, 130);
  EXPECT_DOUBLE_EQ(s.collision_distance, 2.5);
  ASSERT_EQ(s.num_vehicles(), 2);
  // geometry (model.md section 2)
  EXPECT_DOUBLE_EQ(s.geometry.road_y_min, -1.5);
  EXPECT_DOUBLE_EQ(s.geometry.road_y_max, 8.5);
  ASSERT_EQ(s.geometry.booth_y.size(), 2u);
  EXPECT_DOUBLE_EQ(s.geometry.booth_y[0], 7.0);
  EXPECT_DOUBLE_EQ(s.geometry.booth_y[1], 0.0);
  ASSERT_EQ(s.geometry.all_circles().size(), 9u);
  for (std::size_t k = 0; k < 9; ++k) {
    EXPECT_DOUBLE_EQ(s.geometry.all_circles()[k].cx, 50.0 + 3.5 * static_cast<double>(k));
    EXPECT_DOUBLE_EQ(s.geometry.all_circles()[k].cy, 3.5);
    EXPECT_DOUBLE_EQ(s.geometry.all_circles()[k].radius, 3.5);
  }
  // vehicle (model.md section 1)
  EXPECT_DOUBLE_EQ(s.vehicle.wheelbase, 3.0);
  EXPECT_DOUBLE_EQ(s.vehicle.a_min, -2.0);
  EXPECT_DOUBLE_EQ(s.vehicle.a_max, 1.0);
  EXPECT_DOUBLE_EQ(s.vehicle.delta_min, -0.1);
  EXPECT_DOUBLE_EQ(s.vehicle.delta_max, 0.1);
  // cost weights (model.md section 3)
  EXPECT_DOUBLE_EQ(s.costs.w_proximity, 150.0);
  EXPECT_DOUBLE_EQ(s.costs.w_obstacle, 150.0);
  EXPECT_DOUBLE_EQ(s.costs.w_steer, 10.0);
  EXPECT_DOUBLE_EQ(s.costs.w_road, 50.0);
  EXPECT_DOUBLE_EQ(s.costs.v_ref, 3.0);
  EXPECT_DOUBLE_EQ(s.costs.proximity_cap, 1e5);
  EXPECT_EQ(s.costs.lane_form, LaneCostForm::Tracking);
  // initial states (model.md section 7)
  EXPECT_EQ(s.vehicles[0].x0, VehState(0.0, 5.0, 0.0, 3.0));
  EXPECT_EQ(s.vehicles[1].x0, VehState(5.0, 2.0, 0.0, 3.0));
  for (const VehicleSpec& v : s.vehicles) {
    ASSERT_EQ(v.options.size(), 2u);
    EXPECT_EQ(v.options[0].booth, 0);  // "booth: 1" in YAML
    EXPECT_EQ(v.options[1].booth, 1);
    ASSERT_EQ(v.z0.size(), 2u);
  }
  // solver and opinion dynamics (model.md sections 4, 5)
  EXPECT_EQ(s.solver.horizon, 15);
  EXPECT_EQ(s.solver.iterations, 36);
  EXPECT_EQ(s.solver.step_scalings, (std::vector<double>{0.01, 0.5075, 1.005, 1.5025, 2.0}));
  EXPECT_FALSE(s.solver.warm_start);
  EXPECT_EQ(s.ginod.form, GinodForm::Operational);
  EXPECT_EQ(s.ginod.poi_form, PoiForm::Operational);
  EXPECT_EQ(s.ginod.lookahead, 5);
  EXPECT_DOUBLE_EQ(s.ginod.damping, 0.1);
  EXPECT_DOUBLE_EQ(s.ginod.attention_decay, 0.5);
  EXPECT_DOUBLE_EQ(s.ginod.attention_gain, 0.8);
  EXPECT_DOUBLE_EQ(s.ginod.std_epsilon, 1e-5);
  EXPECT_DOUBLE_EQ(s.planner.w_a, 5.0);
  EXPECT_DOUBLE_EQ(s.planner.w_delta, 5.0);
  // the options that reproduce the paper
  EXPECT_FALSE(s.options.keep_control_gradient);
  EXPECT_FALSE(s.options.value_half);
  EXPECT_TRUE(s.options.swap_nominal_index);
}

TEST(ScenarioFiles, E1HasThePapersHomogeneousSettings) {
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  EXPECT_EQ(s.name, "e1_homogeneous");
  expect_paper_common(s);
  EXPECT_DOUBLE_EQ(s.costs.px_lb, 30.0);
  EXPECT_DOUBLE_EQ(s.costs.d_prox, 7.0);
  for (const VehicleSpec& v : s.vehicles) {
    EXPECT_DOUBLE_EQ(v.options[0].weight, 15.0);
    EXPECT_DOUBLE_EQ(v.options[1].weight, 15.0);
    EXPECT_EQ(v.policy, Policy::L0);
  }
  EXPECT_EQ(s.vehicles[0].z0, (std::vector<double>{0.01, -0.01}));
  EXPECT_EQ(s.vehicles[1].z0, (std::vector<double>{-0.01, 0.01}));
  EXPECT_EQ(s.symmetry.seed, 0u);
  EXPECT_EQ(s.symmetry.sigma, 0.0);
  EXPECT_EQ(s.options.l1_opinion_step, L1OpinionStep::Ginod);
}

void expect_heterogeneous(const Scenario& s) {
  expect_paper_common(s);
  EXPECT_DOUBLE_EQ(s.costs.px_lb, 25.0);
  EXPECT_DOUBLE_EQ(s.costs.d_prox, 6.5);
  // w^1_1, w^1_2, w^2_1, w^2_2 = 40, 50, 50, 40
  EXPECT_DOUBLE_EQ(s.vehicles[0].options[0].weight, 40.0);
  EXPECT_DOUBLE_EQ(s.vehicles[0].options[1].weight, 50.0);
  EXPECT_DOUBLE_EQ(s.vehicles[1].options[0].weight, 50.0);
  EXPECT_DOUBLE_EQ(s.vehicles[1].options[1].weight, 40.0);
  EXPECT_EQ(s.symmetry.seed, 1u);
  EXPECT_DOUBLE_EQ(s.symmetry.sigma, 1e-6);
}

TEST(ScenarioFiles, E2HasThePapersHeterogeneousSettingsWithTwoL0Cars) {
  const Scenario s = load_shipped("e2_heterogeneous.yaml");
  EXPECT_EQ(s.name, "e2_heterogeneous");
  expect_heterogeneous(s);
  EXPECT_EQ(s.vehicles[0].policy, Policy::L0);
  EXPECT_EQ(s.vehicles[1].policy, Policy::L0);
  for (const VehicleSpec& v : s.vehicles) EXPECT_EQ(v.z0, (std::vector<double>{0.001, 0.001}));
}

TEST(ScenarioFiles, E3PutsAnL1CarAgainstAnL0CarWithTheLemma3Step) {
  const Scenario s = load_shipped("e3_l1_vs_l0.yaml");
  EXPECT_EQ(s.name, "e3_l1_vs_l0");
  expect_heterogeneous(s);
  EXPECT_EQ(s.vehicles[0].policy, Policy::L1);
  EXPECT_EQ(s.vehicles[1].policy, Policy::L0);
  for (const VehicleSpec& v : s.vehicles) EXPECT_EQ(v.z0, (std::vector<double>{0.01, 0.01}));
  // the authors' L1 shortcut (departure 6) for the L1 car's opinion prediction
  EXPECT_EQ(s.options.l1_opinion_step, L1OpinionStep::Lemma3);
}

TEST(ScenarioFiles, ThreeCarsStartOnTheRoadWithEveryBoothLaneOpen) {
  const Scenario s = load_shipped("three_cars.yaml");
  ASSERT_EQ(s.num_vehicles(), 3);
  ASSERT_EQ(s.geometry.booth_y.size(), 3u);
  for (const VehicleSpec& v : s.vehicles) {
    EXPECT_EQ(v.options.size(), 3u);
    EXPECT_EQ(v.z0.size(), 3u);
    EXPECT_EQ(v.policy, Policy::L0);
    // every car starts on the road
    EXPECT_GT(v.x0(PY), s.geometry.road_y_min);
    EXPECT_LT(v.x0(PY), s.geometry.road_y_max);
  }
  // no booth lane runs through a station circle (the lanes must stay open)
  ASSERT_FALSE(s.geometry.all_circles().empty());
  for (double y : s.geometry.booth_y) {
    for (const Circle& c : s.geometry.all_circles()) {
      EXPECT_GT(std::abs(y - c.cy), c.radius) << "booth lane y = " << y;
    }
  }
}

TEST(ScenarioFiles, MissingFileIsAnError) {
  try {
    load_shipped("no_such_scenario.yaml");
    FAIL() << "no exception";
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("no_such_scenario.yaml"));
    EXPECT_THAT(e.what(), HasSubstr("cannot open"));
  }
}

// The size cap: a file one byte past kMaxScenarioBytes is refused by its
// size, naming the file, its size and the bound, before a byte of it is
// parsed (a sparse file of 100 GiB is refused as it is: reading it would
// take minutes and parsing it all the memory there is); one of exactly the
// bound, a shipped scenario and a long comment, loads.
TEST(ScenarioFiles, AFileOverTheSizeCapIsRefusedBeforeParsing) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(::testing::TempDir()) / "og_scenario_cap";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ifstream in(scenario_path("e1_homogeneous.yaml"), std::ios::binary);
  std::ostringstream e1;
  e1 << in.rdbuf();
  const std::string text = e1.str();
  ASSERT_LT(text.size() + 3, kMaxScenarioBytes);
  // exactly the bound: the scenario and a comment filling it
  const fs::path under = dir / "under.yaml";
  std::ofstream(under, std::ios::binary)
      << text << "# " << std::string(kMaxScenarioBytes - text.size() - 3, 'x') << '\n';
  ASSERT_EQ(fs::file_size(under), kMaxScenarioBytes);
  EXPECT_EQ(scenario_digest(load_scenario_file(under.string())),
            scenario_digest(load_shipped("e1_homogeneous.yaml")));
  // one byte more
  const fs::path over = dir / "over.yaml";
  std::ofstream(over, std::ios::binary)
      << text << "# " << std::string(kMaxScenarioBytes - text.size() - 2, 'x') << '\n';
  ASSERT_EQ(fs::file_size(over), kMaxScenarioBytes + 1);
  try {
    load_scenario_file(over.string());
    FAIL() << "no exception";
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("scenario '" + over.string() +
                                    "' is 1048577 bytes (1.0 MiB), "
                                    "more than the 1048576 bytes (1.0 MiB) a scenario file "
                                    "may hold"));
  }
  const fs::path huge = dir / "huge.yaml";
  std::ofstream(huge, std::ios::binary) << text;
  fs::resize_file(huge, std::uintmax_t{100} << 30);  // sparse
  EXPECT_THAT(load_error_of_file(huge.string()), HasSubstr("is 107374182400 bytes"));
  // and the same bound on a text handed to the loader
  EXPECT_THAT(load_error(text + "# " + std::string(kMaxScenarioBytes, 'x')),
              HasSubstr("more than the 1048576 bytes (1.0 MiB) a scenario may hold"));
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------
// Defaults and shorthands

TEST(ScenarioLoad, MinimalUsesStructDefaults) {
  const Scenario s = load_scenario_string(kMinimal);
  const Scenario d;  // struct defaults
  EXPECT_EQ(s.name, "minimal");
  EXPECT_EQ(s.steps, 10);
  EXPECT_EQ(s.vehicles[0].name, "car1");
  EXPECT_EQ(s.vehicles[1].name, "car2");
  EXPECT_EQ(s.vehicles[1].policy, Policy::L1);
  EXPECT_EQ(s.collision_distance, d.collision_distance);
  EXPECT_EQ(s.vehicle.a_min, d.vehicle.a_min);
  EXPECT_EQ(s.costs.w_barrier, d.costs.w_barrier);
  EXPECT_EQ(s.solver.step_scalings, d.solver.step_scalings);
  EXPECT_EQ(s.ginod.formed_threshold, d.ginod.formed_threshold);
  EXPECT_EQ(s.options.keep_control_gradient, d.options.keep_control_gradient);
  EXPECT_EQ(s.planner.max_evaluations, d.planner.max_evaluations);
  EXPECT_EQ(s.geometry.pass_x, d.geometry.pass_x);
}

TEST(ScenarioLoad, EveryOptionalSectionIsSettable) {
  const std::string yaml = kMinimal + R"(description: all sections
collision_distance: 3.0
vehicle: {wheelbase: 2.5, a_min: -3, a_max: 2, delta_min: -0.2, delta_max: 0.3,
          no_reverse: false}
solver: {horizon: 10, iterations: 4, step_scalings: [1.0, 0.5], stop_tolerance: 1e-6,
         warm_start: true}
ginod: {form: paper, poi_form: paper, lookahead: 8, damping: 0.2, bias: 0.1,
        std_epsilon: 1e-4, attention_decay: 0.4, attention_gain: 0.7, lambda0: 0.5,
        poi_cap: 5, poi_opinion_norm_cutoff: 8, formed_threshold: 0.8, value_bias: 0,
        substeps: 1}
options: {keep_control_gradient: false, value_half: false, swap_nominal_index: true,
          l1_opinion_step: lemma3}
symmetry: {seed: 18446744073709551615, sigma: 1.0e-6}
planner: {w_a: 4, w_delta: 3, max_evaluations: 50, tolerance: 1e-8, fallback_accel: -1.5,
          fallback_heading_gain: 0.25}
)";
  const Scenario s = load_scenario_string(yaml);
  EXPECT_EQ(s.description, "all sections");
  EXPECT_EQ(s.collision_distance, 3.0);
  EXPECT_EQ(s.vehicle.wheelbase, 2.5);
  EXPECT_FALSE(s.vehicle.no_reverse);
  EXPECT_FALSE(s.vehicles[0].dynamics.no_reverse);  // every car's default
  EXPECT_EQ(s.vehicle.delta_max, 0.3);
  EXPECT_EQ(s.solver.horizon, 10);
  EXPECT_EQ(s.solver.step_scalings, (std::vector<double>{1.0, 0.5}));
  EXPECT_TRUE(s.solver.warm_start);
  EXPECT_EQ(s.ginod.form, GinodForm::Paper);
  EXPECT_EQ(s.ginod.poi_form, PoiForm::Paper);
  EXPECT_EQ(s.ginod.lookahead, 8);
  EXPECT_EQ(s.ginod.formed_threshold, 0.8);
  EXPECT_EQ(s.options.l1_opinion_step, L1OpinionStep::Lemma3);
  EXPECT_TRUE(s.options.swap_nominal_index);
  EXPECT_EQ(s.symmetry.seed, 18446744073709551615ull);
  EXPECT_EQ(s.planner.fallback.accel, -1.5);
  EXPECT_EQ(s.planner.max_evaluations, 50);
}

TEST(ScenarioLoad, OptionalCostAndGeometryFieldsAreReadListedCirclesFirst) {
  std::string yaml = edit("  d_prox: 7.0\n",
                          "  d_prox: 7.0\n  lane_form: reward\n  reward_width: 2.0\n"
                          "  w_heading: 2.0\n  v_min: 1.5\n");
  yaml =
      std::string(yaml).replace(yaml.find("  obstacle_row:"), std::string("  obstacle_row:").size(),
                                "  road_y_min: -2\n  road_y_max: 9\n  pass_x: 90\n"
                                "  obstacles: [{cx: 10, cy: 1, radius: 0.5}]\n  obstacle_row:");
  const Scenario s = load_scenario_string(yaml);
  EXPECT_EQ(s.costs.lane_form, LaneCostForm::Reward);
  EXPECT_EQ(s.costs.reward_width, 2.0);
  EXPECT_EQ(s.costs.w_heading, 2.0);
  EXPECT_EQ(s.costs.v_min, 1.5);
  EXPECT_EQ(s.geometry.road_y_min, -2.0);
  EXPECT_EQ(s.geometry.pass_x, 90.0);
  // the listed circle first, then the row's 9
  ASSERT_EQ(s.geometry.all_circles().size(), 10u);
  EXPECT_EQ(s.geometry.all_circles()[0].cx, 10.0);
  EXPECT_EQ(s.geometry.all_circles()[0].radius, 0.5);
  EXPECT_EQ(s.geometry.all_circles()[9].cx, 78.0);
}

TEST(ScenarioLoad, SeveralObstacleRowsGenerateTheirCirclesInOrder) {
  const std::string yaml =
      edit("  obstacle_row: {x_start: 50, x_spacing: 3.5, x_end: 80, y: 3.5, radius: 3.5}",
           "  obstacle_rows:\n    - {x_start: 0, x_spacing: 1, x_end: 3, y: 1, radius: 0.4}\n"
           "    - {x_start: 0, x_spacing: 2, x_end: 3, y: 2, radius: 0.4}");
  const Scenario s = load_scenario_string(yaml);
  ASSERT_EQ(s.geometry.all_circles().size(), 5u);  // x = 0, 1, 2 and x = 0, 2
  EXPECT_EQ(s.geometry.all_circles()[3].cy, 2.0);
  EXPECT_EQ(s.geometry.all_circles()[4].cx, 2.0);
}

TEST(ScenarioLoad, PoliciesRoundTripThroughTheirNamesAndL2IsRefused) {
  EXPECT_EQ(to_string(Policy::L0), "L0");
  EXPECT_EQ(to_string(Policy::L1), "L1");
  EXPECT_EQ(policy_from_string("L0"), Policy::L0);
  EXPECT_EQ(policy_from_string("L1"), Policy::L1);
  EXPECT_THROW(policy_from_string("L2"), ScenarioError);
}

// ---------------------------------------------------------------------------
// Malformed input: rejected, and the message names the field

TEST(ScenarioErrors, NamesTheOrigin) {
  EXPECT_THAT(load_error(edit("dt: 0.2", "dt: -0.2"), "foo.yaml"),
              HasSubstr("scenario 'foo.yaml': field 'dt': must be positive, got -0.2"));
}

TEST(ScenarioErrors, MissingRequiredField) {
  const std::string no_vehicles = kMinimal.substr(0, kMinimal.find("vehicles:"));
  EXPECT_THAT(load_error(no_vehicles), HasSubstr("missing required field 'vehicles'"));
  EXPECT_THAT(load_error(edit("dt: 0.2\n", "")), HasSubstr("missing required field 'dt'"));
  EXPECT_THAT(load_error(edit("  d_prox: 7.0\n", "")),
              HasSubstr("missing required field 'costs.d_prox'"));
  EXPECT_THAT(load_error(edit("    policy: L0\n", "")),
              HasSubstr("missing required field 'vehicles[0].policy'"));
  EXPECT_THAT(load_error(edit("  obstacle_row: {x_start: 50, x_spacing: 3.5, x_end: 80, y: 3.5, "
                              "radius: 3.5}\n",
                              "")),
              HasSubstr("missing required field 'geometry.obstacles'"));
  EXPECT_THAT(load_error(edit("{booth: 2, weight: 15}", "{booth: 2}")),
              HasSubstr("missing required field 'vehicles[0].options[1].weight'"));
}

TEST(ScenarioErrors, AValueOfTheWrongTypeNamesTheFieldAndWhatItExpects) {
  EXPECT_THAT(load_error(edit("d_prox: 7.0", "d_prox: abc")),
              HasSubstr("field 'costs.d_prox': expected a number, got 'abc'"));
  EXPECT_THAT(load_error(edit("x0: [0, 5, 0, 3]", "x0: 5")),
              HasSubstr("field 'vehicles[0].x0': expected a sequence of 4 numbers"));
  EXPECT_THAT(load_error(edit("x0: [0, 5, 0, 3]", "x0: [0, 5, 0]")),
              HasSubstr("field 'vehicles[0].x0': expected a sequence of 4 numbers"));
  EXPECT_THAT(load_error(edit("x0: [5, 2, 0, 3]", "x0: [5, 2, zero, 3]")),
              HasSubstr("field 'vehicles[1].x0[2]': expected a number, got 'zero'"));
  EXPECT_THAT(load_error(edit("steps: 10", "steps: 10.5")),
              HasSubstr("field 'steps': expected an integer, got '10.5'"));
  EXPECT_THAT(load_error(edit("policy: L1", "policy: L2")),
              HasSubstr("field 'vehicles[1].policy': expected one of L0|L1, got 'L2'"));
  EXPECT_THAT(load_error(kMinimal + "options: {value_half: yes}\n"),
              HasSubstr("field 'options.value_half': expected true or false"));
  EXPECT_THAT(load_error(kMinimal + "costs2: 1\n"), HasSubstr("unknown field 'costs2'"));
  EXPECT_THAT(load_error(kMinimal + "solver: 3\n"),
              HasSubstr("field 'solver': expected a mapping"));
  EXPECT_THAT(load_error(kMinimal + "ginod: {form: Operational}\n"),
              HasSubstr("field 'ginod.form': expected one of operational|paper"));
}

TEST(ScenarioErrors, InfinityAndNaNAreRefused) {
  EXPECT_THAT(load_error(edit("d_prox: 7.0", "d_prox: .inf")),
              HasSubstr("field 'costs.d_prox': must be a finite number"));
  EXPECT_THAT(load_error(edit("d_prox: 7.0", "d_prox: nan")),
              HasSubstr("field 'costs.d_prox': must be a finite number"));
  EXPECT_THAT(load_error(edit("d_prox: 7.0", "d_prox: 1e999")), HasSubstr("field 'costs.d_prox'"));
}

TEST(ScenarioErrors, ValuesOutOfRangeAreRefusedWithTheRange) {
  EXPECT_THAT(load_error(edit("dt: 0.2", "dt: -0.2")),
              HasSubstr("field 'dt': must be positive, got -0.2"));
  EXPECT_THAT(load_error(edit("dt: 0.2", "dt: 0")), HasSubstr("field 'dt': must be positive"));
  EXPECT_THAT(load_error(edit("steps: 10", "steps: 0")),
              HasSubstr("field 'steps': must be at least 1, got 0"));
  EXPECT_THAT(load_error(kMinimal + "solver: {horizon: 1}\n"),
              HasSubstr("field 'solver.horizon': must be at least 2"));
  EXPECT_THAT(load_error(kMinimal + "solver: {iterations: 0}\n"),
              HasSubstr("field 'solver.iterations': must be at least 1"));
  EXPECT_THAT(load_error(kMinimal + "solver: {step_scalings: []}\n"),
              HasSubstr("field 'solver.step_scalings': must not be empty"));
  EXPECT_THAT(load_error(kMinimal + "solver: {step_scalings: [1, 0]}\n"),
              HasSubstr("field 'solver.step_scalings[1]': must be positive, got 0"));
  // lookahead must leave room for xbar[L + 1] (the L1 planner) in the horizon
  EXPECT_THAT(load_error(kMinimal + "solver: {horizon: 6}\n"),
              HasSubstr("field 'ginod.lookahead': must be in [0, solver.horizon - 2] = [0, 4], "
                        "got 5"));
  EXPECT_THAT(load_error(kMinimal + "ginod: {lookahead: -1}\n"),
              HasSubstr("field 'ginod.lookahead'"));
  EXPECT_THAT(load_error(kMinimal + "vehicle: {a_min: 1, a_max: 1}\n"),
              HasSubstr("field 'vehicle.a_min': control box"));
  EXPECT_THAT(load_error(kMinimal + "vehicle: {delta_min: 0.2}\n"),
              HasSubstr("field 'vehicle.delta_min': control box"));
  EXPECT_THAT(load_error(edit("radius: 3.5", "radius: 0")),
              HasSubstr("field 'geometry.obstacle_row.radius': must be positive"));
}

TEST(ScenarioErrors, OpinionsNeedOneEntryPerOptionAndNoListMayBeEmpty) {
  EXPECT_THAT(load_error(edit("z0: [-0.01, 0.01]", "z0: [-0.01, 0.01, 0.0]")),
              HasSubstr("field 'vehicles[1].z0': expected 2 entries (one per option), got 3"));
  EXPECT_THAT(load_error(edit("z0: [0.01, -0.01]", "z0: [0.01]")),
              HasSubstr("field 'vehicles[0].z0': expected 2 entries (one per option), got 1"));
  EXPECT_THAT(load_error(edit("    options:\n      - {booth: 1, weight: 15}\n      - {booth: 2, "
                              "weight: 15}\n    z0: [0.01, -0.01]",
                              "    options: []\n    z0: []")),
              HasSubstr("field 'vehicles[0].options': must not be empty"));
  EXPECT_THAT(load_error(kMinimal.substr(0, kMinimal.find("vehicles:")) + "vehicles: []\n"),
              HasSubstr("field 'vehicles': must not be empty"));
}

TEST(ScenarioErrors, ABoothOutOfRangeOrListedTwiceIsRefused) {
  EXPECT_THAT(load_error(edit("{booth: 2, weight: 15}", "{booth: 3, weight: 15}")),
              HasSubstr("field 'vehicles[0].options[1].booth': booth 3 out of range"));
  EXPECT_THAT(load_error(edit("{booth: 1, weight: 15}", "{booth: 0, weight: 15}")),
              HasSubstr("field 'vehicles[0].options[0].booth': must be at least 1, got 0"));
  EXPECT_THAT(load_error(edit("{booth: 2, weight: 15}", "{booth: 1, weight: 15}")),
              HasSubstr("field 'vehicles[0].options[1].booth': booth 1 listed twice"));
}

TEST(ScenarioErrors, UnknownAndDuplicateKeys) {
  EXPECT_THAT(load_error(kMinimal + "solver: {iteratons: 36}\n"),
              HasSubstr("unknown field 'solver.iteratons'"));
  EXPECT_THAT(load_error(edit("    policy: L0\n", "    policy: L0\n    polcy: L1\n")),
              HasSubstr("unknown field 'vehicles[0].polcy'"));
  EXPECT_THAT(load_error(edit("{booth: 1, weight: 15}", "{booth: 1, weight: 15, wieght: 2}")),
              HasSubstr("unknown field 'vehicles[0].options[0].wieght'"));
  EXPECT_THAT(load_error(kMinimal + "dt: 0.1\n"), HasSubstr("duplicate field 'dt'"));
}

TEST(ScenarioErrors, YamlSyntaxErrorNamesFileAndLine) {
  // an unclosed flow sequence on line 3
  const std::string bad = "name: broken\ndt: 0.2\nsteps: [10\n";
  const std::string msg = load_error(bad, "broken.yaml");
  EXPECT_THAT(msg, HasSubstr("scenario 'broken.yaml'"));
  EXPECT_THAT(msg, HasSubstr("YAML syntax error at line"));
  // bad indentation on line 6
  const std::string bad2 = edit("  px_lb: 30.0", "   px_lb: 30.0");
  const std::string msg2 = load_error(bad2, "indent.yaml");
  EXPECT_THAT(msg2, HasSubstr("scenario 'indent.yaml': YAML syntax error at line 9"));
  EXPECT_THAT(load_error("", "empty.yaml"), HasSubstr("scenario 'empty.yaml'"));
  EXPECT_THAT(load_error("- 1\n- 2\n"), HasSubstr("expected a mapping at the top level"));
}

TEST(ScenarioErrors, FieldErrorsCarryTheLine) {
  EXPECT_THAT(load_error(edit("d_prox: 7.0", "d_prox: abc")), HasSubstr("(line 8)"));
}

TEST(ScenarioErrors, OptionsForOneShapeOfTheGameAreRefusedElsewhere) {
  // departure 5 swaps two indices, Lemma 3 is 2 x 2, the paper form matches
  // options by index: on any other game the loader says so (no silent
  // fallback to another model)
  const std::string three = scenario_path("three_cars.yaml");
  Scenario t = load_scenario_file(three);
  t.options.swap_nominal_index = true;
  EXPECT_THROW(validate_scenario(t), ScenarioError);
  try {
    validate_scenario(t);
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("field 'options.swap_nominal_index': is defined for two "
                                    "vehicles"));
  }
  EXPECT_THAT(load_error(kMinimal + "options: {l1_opinion_step: lemma3}\n"), HasSubstr(""));
  const std::string third =
      "  - x0: [10, 1, 0, 3]\n    options: [{booth: 1, weight: 15}, {booth: "
      "2, weight: 15}]\n    z0: [0, 0]\n    policy: L0\n";
  EXPECT_THAT(load_error(kMinimal + third + "options: {l1_opinion_step: lemma3}\n"),
              HasSubstr("field 'options.l1_opinion_step': 'lemma3' is defined for two vehicles"));
  EXPECT_THAT(load_error(kMinimal + third + "options: {swap_nominal_index: true}\n"),
              HasSubstr("field 'options.swap_nominal_index'"));
  const std::string one_option = edit(
      "      - {booth: 1, weight: 15}\n      - {booth: 2, weight: 15}\n"
      "    z0: [-0.01, 0.01]",
      "      - {booth: 1, weight: 15}\n    z0: [-0.01]");
  EXPECT_THAT(load_error(one_option + "ginod: {form: paper}\n"),
              HasSubstr("field 'ginod.form': 'paper' matches options across vehicles by index"));
  EXPECT_EQ(load_error(one_option), "");
  EXPECT_EQ(load_error(kMinimal + "options: {swap_nominal_index: true, l1_opinion_step: lemma3}\n"
                                  "ginod: {form: paper, value_bias: 0, substeps: 1}\n"),
            "");
  EXPECT_THAT(load_error(kMinimal + "options: {l1_opinion_step: lemma3}\n"),
              HasSubstr("'lemma3' is the authors' one-step shortcut"));
  // with interaction groups a car may play a game of its own: both are refused
  EXPECT_THAT(load_error(kMinimal + "options: {swap_nominal_index: true}\n"
                                    "solver: {max_players: 2}\n"),
              HasSubstr("field 'options.swap_nominal_index': is defined for the game of the two "
                        "vehicles, not for interaction groups"));
  EXPECT_THAT(
      load_error(kMinimal + "options: {l1_opinion_step: lemma3}\n"
                            "ginod: {value_bias: 0, substeps: 1}\nsolver: {max_players: 1}\n"),
      HasSubstr("field 'options.l1_opinion_step': is defined for the game of the two"));
}

// The subgames a step solves are bounded: every car's combinations without
// groups, the largest group's with them (so a scenario of many cars needs
// interaction groups, and a group of too many cars is refused).
TEST(ScenarioErrors, TheGamesOfAStepAreBounded) {
  const Scenario eight = load_scenario_file(scenario_path("eight_cars_four_booths_robust.yaml"));
  ASSERT_EQ(eight.num_vehicles(), 8);
  EXPECT_NO_THROW(validate_scenario(eight));  // groups of two: at most 9 games a group
  Scenario t = eight;
  t.solver.max_players = 0;  // 2^4 3^4 = 1296 subgames
  try {
    validate_scenario(t);
    ADD_FAILURE() << "1296 subgames accepted";
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("field 'vehicles': the option counts give more than 256"));
  }
  t.solver.max_players = 6;  // 3^4 2^2 = 324 games in a group of six
  try {
    validate_scenario(t);
    ADD_FAILURE() << "groups of 324 games accepted";
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("field 'solver.max_players': a group of 6 of these cars has "
                                    "324 combinations of options"));
  }
  t.solver.max_players = 5;  // 3^4 2 = 162
  EXPECT_NO_THROW(validate_scenario(t));
}

// planner.reachable_games restricts the games of interaction groups and
// gives the cars of a game different numbers of options: refused without
// groups and with the paper's GiNOD form, naming the field.
TEST(ScenarioErrors, ReachableGamesNeedGroupsAndTheOperationalForm) {
  const Scenario every = load_scenario_file(scenario_path("eight_cars_every_booth_robust.yaml"));
  EXPECT_TRUE(every.planner.reach.games);
  EXPECT_NO_THROW(validate_scenario(every));
  EXPECT_THAT(load_error(kMinimal + "planner: {reachable_games: true}\n"),
              HasSubstr("field 'planner.reachable_games': restricts the games of interaction "
                        "groups: it needs solver.max_players > 0"));
  Scenario t = every;
  t.ginod.form = GinodForm::Paper;
  try {
    validate_scenario(t);
    ADD_FAILURE() << "reachable_games with ginod.form paper accepted";
  } catch (const ScenarioError& e) {
    EXPECT_THAT(e.what(), HasSubstr("field 'planner.reachable_games': gives the cars of a game "
                                    "different numbers of options"));
  }
}

TEST(ScenarioErrors, CountsAndMagnitudesHaveBounds) {
  EXPECT_THAT(load_error(kMinimal + "solver: {iterations: 2000000000}\n"),
              HasSubstr("field 'solver.iterations': must be at most 1000"));
  EXPECT_THAT(load_error(edit("dt: 0.2", "dt: 1e12")), HasSubstr("field 'dt': must be at most 1"));
  EXPECT_THAT(load_error(kMinimal + "symmetry: {sigma: 1e308}\n"),
              HasSubstr("field 'symmetry.sigma': must be at most 1"));
  EXPECT_THAT(load_error(edit("radius: 3.5}",
                              "radius: 3.5}\n  obstacle_rows: [{x_start: 0, "
                              "x_spacing: 0.001, x_end: 100000, y: 0, radius: 1}]")),
              HasSubstr("field 'geometry.obstacle_rows[0].x_spacing': the row would generate more "
                        "than 1000 circles"));
  std::string many = "  booth_y: [";
  for (int i = 0; i < 17; ++i) many += (i ? ", " : "") + std::to_string(i);
  EXPECT_THAT(load_error(edit("  booth_y: [7.0, 0.0", many)),
              HasSubstr("field 'geometry.booth_y': must have at most 16 entries, got 17"));
}

TEST(ScenarioErrors, NamesAreIdentifiers) {
  // names reach file names and plot titles: letters, digits, _ . - only
  EXPECT_THAT(load_error(edit("name: minimal", "name: \"x\\n!touch /tmp/pwned\"")),
              HasSubstr("field 'name': may hold only letters, digits"));
  EXPECT_THAT(load_error(edit("  - x0: [0, 5, 0, 3]", "  - name: \"car 1\"\n    x0: [0, 5, 0, 3]")),
              HasSubstr("field 'vehicles[0].name': may hold only"));
}

TEST(ScenarioLoad, PerVehicleDynamicsStartFromTheSharedDefault) {
  const Scenario s =
      load_scenario_string(kMinimal + "vehicle: {wheelbase: 2.5, a_max: 1.5}\n", "t.yaml");
  EXPECT_EQ(s.vehicles[0].dynamics.wheelbase, 2.5);
  EXPECT_EQ(s.vehicles[1].dynamics.a_max, 1.5);
  const Scenario t = load_scenario_string(
      edit("    policy: L1\n",
           "    policy: L1\n    dynamics: {wheelbase: 6.0, delta_max: 0.05}\n") +
      "vehicle: {wheelbase: 2.5}\n");
  EXPECT_EQ(t.vehicles[0].dynamics.wheelbase, 2.5);
  EXPECT_EQ(t.vehicles[1].dynamics.wheelbase, 6.0);  // its own
  EXPECT_EQ(t.vehicles[1].dynamics.delta_max, 0.05);
  EXPECT_EQ(t.vehicles[1].dynamics.a_min, -2.0);  // the default's
  EXPECT_EQ(t.dynamics()[1].wheelbase, 6.0);
  EXPECT_THAT(load_error(edit("    policy: L1\n", "    policy: L1\n    dynamics: {a_min: 2}\n")),
              HasSubstr("field 'vehicles[1].dynamics.a_min': control box"));
  EXPECT_THAT(load_error(edit("    policy: L1\n", "    policy: L1\n    dynamics: {a_min: -0.5}\n")),
              HasSubstr("field 'planner.fallback_accel': must lie in the control box of every "
                        "vehicle"));
  EXPECT_NE(scenario_digest(t), scenario_digest(load_scenario_string(kMinimal)));
}

TEST(ScenarioReference, ListsEveryFieldOfTheDigest) {
  // the reference and the digest walk the same field lists: every key of the
  // canonical text (lists indexed as [i]) is documented
  const std::string ref = scenario_reference();
  const Scenario s = load_shipped("three_cars.yaml");
  std::istringstream canon(scenario_canonical_text(s));
  std::string line;
  int keys = 0;
  while (std::getline(canon, line)) {
    std::string key = line.substr(0, line.find('='));
    if (key == "format") continue;
    // vehicles[2].options[1].booth -> vehicles[i].options[i].booth
    std::string generic;
    for (std::size_t i = 0; i < key.size(); ++i) {
      if (key[i] == '[') {
        generic += "[i]";
        i = key.find(']', i);
      } else {
        generic += key[i];
      }
    }
    for (const char* suffix : {".size", ".present"}) {
      const std::string suf(suffix);
      if (generic.size() > suf.size() && generic.ends_with(suf)) {
        generic.resize(generic.size() - suf.size());
      }
    }
    // fixed-size entries and number lists are documented as the whole field
    if (generic.ends_with("[i]")) generic.resize(generic.size() - 3);
    EXPECT_NE(ref.find("\n" + generic + " "), std::string::npos) << generic;
    ++keys;
  }
  EXPECT_GT(keys, 100);
  EXPECT_NE(ref.find("solver.horizon"), std::string::npos);
  EXPECT_NE(ref.find("REQUIRED"), std::string::npos);
}

// ---------------------------------------------------------------------------
// Digest

TEST(ScenarioDigest, StableUnderReformatting) {
  const std::string reformatted = R"(# the same scenario, written differently
name: "minimal"
steps: 10          # order of keys does not matter
dt: 2.0e-1
costs: {px_lb: 30, d_prox: 7}
geometry:
  obstacle_row:
    x_start: 50.0
    x_spacing: 3.50
    x_end: 80
    y: 3.5
    radius: 3.5
  booth_y:
    - 7
    - 0
vehicles:
  - {x0: [0.0, 5.0, 0.0, 3.0], options: [{weight: 15, booth: 1}, {booth: 2, weight: 15.0}],
     z0: [1e-2, -1e-2], policy: L0}
  - name: car2                 # the default name, written out
    x0: [5, 2, 0, 3]
    options: [{booth: 1, weight: 15}, {booth: 2, weight: 15}]
    z0: [-0.01, 0.01]
    policy: L1
solver: {horizon: 15}          # the default, written out
)";
  const Scenario a = load_scenario_string(kMinimal);
  const Scenario b = load_scenario_string(reformatted);
  EXPECT_EQ(scenario_digest(a), scenario_digest(b));
  EXPECT_EQ(scenario_canonical_text(a), scenario_canonical_text(b));
  EXPECT_EQ(scenario_digest(a).size(), 16u);
  EXPECT_EQ(scenario_digest(a).find_first_not_of("0123456789abcdef"), std::string::npos);
}

TEST(ScenarioDigest, ChangesWithAnyValue) {
  const std::string base = scenario_digest(load_scenario_string(kMinimal));
  const std::vector<std::pair<std::string, std::string>> edits = {
      {"dt: 0.2", "dt: 0.1"},
      {"steps: 10", "steps: 11"},
      {"d_prox: 7.0", "d_prox: 7.000000000000001"},
      {"z0: [0.01, -0.01]", "z0: [0.01, -0.02]"},
      {"{booth: 1, weight: 15}", "{booth: 1, weight: 16}"},
      {"policy: L1", "policy: L0"},
      {"x_end: 80", "x_end: 82"},  // one circle more (x = 81.5)
      {"name: minimal", "name: minimal2"},
  };
  for (const auto& [from, to] : edits) {
    EXPECT_NE(scenario_digest(load_scenario_string(edit(from, to))), base) << from << " -> " << to;
  }
  EXPECT_NE(scenario_digest(load_scenario_string(kMinimal + "symmetry: {seed: 2}\n")), base);
  EXPECT_NE(scenario_digest(load_scenario_string(kMinimal + "options: {value_half: false}\n")),
            base);
}

}  // namespace
}  // namespace og
