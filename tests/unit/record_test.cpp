// The episode record: trajectory.csv columns and values, the summary derived
// from hand-made records, summary.json and episode.png.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <csignal>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "planning/reachability.hpp"
#include "planning/safety_filter.hpp"
#include "record/record.hpp"
#include "scenario/scenario.hpp"

#include "support.hpp"

namespace og {
namespace {

using test::load_shipped;

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Toll station of model.md section 2 (defaults: road -1.5..8.5, station x in
// [50, 80], pass_x 85), booth 1 at y = 7 (upper), booth 2 at y = 0 (lower).
std::string two_car_yaml(int options2 = 2) {
  std::string opts2 = "[{booth: 1, weight: 15}, {booth: 2, weight: 15}]";
  std::string z2 = "[0, 0]";
  if (options2 == 1) {
    opts2 = "[{booth: 2, weight: 15}]";
    z2 = "[0]";
  }
  return R"(name: record_test
dt: 0.2
steps: 60
geometry:
  booth_y: [7.0, 0.0]
  obstacle_row: {x_start: 50, x_spacing: 3.5, x_end: 80, y: 3.5, radius: 3.5}
costs: {d_prox: 7.0, px_lb: 30.0}
vehicles:
  - x0: [0, 7.2, 0, 3]
    options: [{booth: 1, weight: 15}, {booth: 2, weight: 15}]
    z0: [0, 0]
    policy: L1
  - x0: [-3, -0.2, 0, 3]
    options: )" +
         opts2 + R"(
    z0: )" +
         z2 + R"(
    policy: L0
)";
}

Scenario two_cars() { return load_scenario_string(two_car_yaml(), "record_test"); }

// A fresh, empty directory for one test's files.
fs::path test_dir(const std::string& name) {
  const fs::path d = fs::path(OG_BINARY_DIR) / "test_record_out" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

StepRecord make_row(int k, double dt, std::vector<VehState> x, std::vector<Eigen::VectorXd> z) {
  StepRecord r;
  r.step = k;
  r.t = k * dt;
  r.x = std::move(x);
  for (std::size_t i = 0; i < r.x.size(); ++i) r.u.push_back(VehControl(0.1 * k, -0.01 * k));
  r.z = std::move(z);
  r.lambda.assign(r.x.size(), 0.0);
  r.poi.assign(r.x.size(), 1.0);
  r.plan_ms = k + 1.0;
  return r;
}

// Two cars driving along +x at 10 m/s (2 m per step) for 60 steps: car 1 in
// the upper lane (y = 7.2), car 2 three metres behind in the lower lane
// (y = -0.2), both clear of the station circles. Hand-placed events:
//   step 10: car 2 swerves up to y = 5 -> the closest approach, sqrt(9 + 4.84)
//   step 30: car 2 at y = -2, off the road (below -1.5)
// Agent 1's opinion grows as z = (0.1 k, 0): softmax max > 0.9 first at k = 22
// (0.1 k > ln 9 = 2.197); agent 2 stays neutral.
// Rows of a two-car scenario whose numbers need every digit to come back
// (pi, 2/3, 1e-300, 1e-17, a double just below 3), varying with the step.
std::vector<StepRecord> awkward_rows(const Scenario& s, int n) {
  std::vector<StepRecord> rows;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd z1(2), z2(2);
    z1 << 1.0 / 3.0 + k, -1e-300;
    z2 << 0.1 * k, 12345.678901234567;
    StepRecord r = make_row(k, s.dt,
                            {VehState(std::acos(-1.0) + k, 2.0 / 3.0, -0.1, 3.0 + k),
                             VehState(5.0, 1e-17, 0.0, 2.9999999999999996)},
                            {z1, z2});
    r.lambda = {0.7, std::exp(1.0)};
    r.poi = {1.0, 9.999999999999998};
    r.safety = {k, -1};
    rows.push_back(r);
  }
  return rows;
}

EpisodeRecord crossing_record(const Scenario& s) {
  EpisodeRecord rec;
  for (int k = 0; k < 60; ++k) {
    VehState c1(2.0 * k, 7.2, 0.0, 10.0);
    VehState c2(2.0 * k - 3.0, -0.2, 0.0, 10.0);
    if (k == 10) c2(PY) = 5.0;
    if (k == 30) c2(PY) = -2.0;
    Eigen::VectorXd z1(2), z2(2);
    z1 << 0.1 * k, 0.0;
    z2 << 0.0, 0.0;
    rec.steps.push_back(make_row(k, s.dt, {c1, c2}, {z1, z2}));
  }
  rec.final_state = {VehState(120.0, 7.2, 0.0, 10.0), VehState(117.0, -0.2, 0.0, 10.0)};
  return rec;
}

// ---------------------------------------------------------------------------
// trajectory.csv

TEST(Trajectory, TwoCarsGiveTheDocumentedColumnsInOrder) {
  const std::vector<std::string> expected = {
      "step",      "t",          "car1_px",       "car1_py",    "car1_phi",      "car1_v",
      "car1_a",    "car1_delta", "car2_px",       "car2_py",    "car2_phi",      "car2_v",
      "car2_a",    "car2_delta", "agent1_z1",     "agent1_z2",  "agent1_lambda", "agent1_poi",
      "agent2_z1", "agent2_z2",  "agent2_lambda", "agent2_poi", "car1_filter",   "car2_filter"};
  EXPECT_EQ(trajectory_columns(two_cars()), expected);
}

TEST(Trajectory, ColumnsFollowTheOptionCount) {
  const Scenario s = load_scenario_string(two_car_yaml(1));
  const auto cols = trajectory_columns(s);
  ASSERT_EQ(cols.size(), 2u + 12u + 4u + 3u + 2u);
  EXPECT_EQ(cols[18], "agent2_z1");
  EXPECT_EQ(cols[19], "agent2_lambda");
  EXPECT_EQ(cols[20], "agent2_poi");
  EXPECT_EQ(cols.back(), "car2_filter");
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

TEST(Trajectory, WriterRoundTripsValues) {
  const Scenario s = two_cars();
  const fs::path file = test_dir("writer") / "trajectory.csv";
  const std::vector<StepRecord> rows = awkward_rows(s, 3);
  {
    TrajectoryWriter w(file.string(), s);
    EXPECT_EQ(w.path(), file.string());
    for (const StepRecord& r : rows) w.write(r);
  }
  std::ifstream in(file);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  const auto header = trajectory_columns(s);
  EXPECT_EQ(split(line), header);
  for (const StepRecord& r : rows) {
    ASSERT_TRUE(std::getline(in, line));
    const auto cells = split(line);
    ASSERT_EQ(cells.size(), header.size());
    std::vector<double> v;
    for (const auto& c : cells) v.push_back(std::strtod(c.c_str(), nullptr));
    EXPECT_EQ(cells[0], std::to_string(r.step));
    EXPECT_EQ(v[1], r.t);
    for (int i = 0; i < 2; ++i) {
      for (int k = 0; k < 4; ++k) EXPECT_EQ(v[2 + 6 * i + k], r.x[i](k));
      for (int k = 0; k < 2; ++k) EXPECT_EQ(v[6 + 6 * i + k], r.u[i](k));
      EXPECT_EQ(v[14 + 4 * i], r.z[i](0));
      EXPECT_EQ(v[15 + 4 * i], r.z[i](1));
      EXPECT_EQ(v[16 + 4 * i], r.lambda[i]);
      EXPECT_EQ(v[17 + 4 * i], r.poi[i]);
      EXPECT_EQ(cells[22 + i], std::to_string(r.safety[i]));
    }
  }
  EXPECT_FALSE(std::getline(in, line)) << "one line per row, nothing more";
}

TEST(Trajectory, ReaderReadsBackWhatTheWriterWrote) {
  const Scenario s = two_cars();
  const fs::path file = test_dir("reader") / "trajectory.csv";
  const std::vector<StepRecord> rows = awkward_rows(s, 4);
  {
    TrajectoryWriter w(file.string(), s);
    for (const StepRecord& r : rows) w.write(r);
  }
  const EpisodeRecord back = read_trajectory(file.string(), s);
  ASSERT_EQ(back.steps.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const StepRecord& a = rows[k];
    const StepRecord& b = back.steps[k];
    EXPECT_EQ(b.step, a.step);
    EXPECT_EQ(b.t, a.t);
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(b.x[i], a.x[i]) << "step " << k << " car " << i + 1;
      EXPECT_EQ(b.u[i], a.u[i]);
      EXPECT_EQ(b.z[i], a.z[i]);
      EXPECT_EQ(b.lambda[i], a.lambda[i]);
      EXPECT_EQ(b.poi[i], a.poi[i]);
      EXPECT_EQ(b.safety[i], a.safety[i]);
    }
  }
}

TEST(Trajectory, ReaderRefusesAnotherScenarioAndBadCellsNamingTheLine) {
  const Scenario s = two_cars();
  const fs::path dir = test_dir("reader_bad");
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  };
  std::string header;
  for (const auto& c : trajectory_columns(s)) header += (header.empty() ? "" : ",") + c;
  const std::string good_row = "0,0,1,2,0,3,0,0,1,2,0,3,0,0,0.5,0.5,1,1,0.5,0.5,1,1,0,0";
  ASSERT_NO_THROW(read_trajectory(write("good.csv", header + "\n" + good_row + "\n"), s));
  auto message = [&](const std::string& path) {
    try {
      read_trajectory(path, s);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message((dir / "missing.csv").string()), HasSubstr("cannot open"));
  EXPECT_THAT(message(write("header.csv", "step,t,car1_px\n0,0,1\n")), HasSubstr("header"));
  std::string cell = good_row;
  cell.replace(cell.find(",1,2,"), 5, ",x,2,");
  EXPECT_THAT(message(write("cell.csv", header + "\n" + good_row + "\n" + cell + "\n")),
              HasSubstr("line 3: cell 3 is not a finite number"));
  EXPECT_THAT(message(write("short.csv", header + "\n0,0,1\n")), HasSubstr("line 2: 3 cells"));
  EXPECT_THAT(message(write("inf.csv", header + "\n" + good_row.substr(0, 4) + "inf" +
                                           good_row.substr(5) + "\n")),
              HasSubstr("not a finite number"));
}

TEST(Summary, SaysWhenTheBoothDiffersFromTheOpinionAndWhy) {
  const Scenario s = two_cars();
  EpisodeRecord rec = crossing_record(s);
  // car 2 favours booth 1 (the upper lane) all along but drives the lower
  // lane through the station: from some step on the upper lane is out of
  // its reach, and the summary says from which
  for (StepRecord& row : rec.steps) row.z[1] << 1.0, 0.0;
  const EpisodeSummary sum = summarize(s, rec);
  EXPECT_EQ(sum.vehicles[0].booth, 1);
  EXPECT_EQ(sum.vehicles[0].opinion_booth, 1);
  EXPECT_EQ(sum.vehicles[0].booth_reason, "");
  EXPECT_EQ(sum.vehicles[1].booth, 2);
  EXPECT_EQ(sum.vehicles[1].opinion_booth, 1);
  EXPECT_THAT(sum.vehicles[1].booth_reason, HasSubstr("booth 1 out of reach from step "));
  // the step named is one at which the lane change no longer clears the circles
  const int from = std::stoi(sum.vehicles[1].booth_reason.substr(31));
  const std::vector<Circle> circles = s.geometry.all_circles();
  EXPECT_FALSE(lane_reachable(s.vehicles[1].dynamics, rec.steps[from].x[1], 7.0, circles,
                              s.planner.reach, s.planner.reach.margin, s.dt));
  EXPECT_TRUE(lane_reachable(s.vehicles[1].dynamics, rec.steps[from - 1].x[1], 7.0, circles,
                             s.planner.reach, s.planner.reach.margin, s.dt));
}

TEST(Summary, CountsTheStepsTheSafetyFilterChangedPerCarAndAction) {
  const Scenario s = two_cars();
  EpisodeRecord rec = crossing_record(s);
  // car 1: replaced at steps 3 (turn), 4 (turn), 7 (brake); car 2 reports
  // nothing (an agent without a filter) except a kept plan at step 5
  for (StepRecord& row : rec.steps) row.safety = {0, -1};
  rec.steps[3].safety[0] = 1;
  rec.steps[4].safety[0] = 1;
  rec.steps[7].safety[0] = 4;
  rec.steps[5].safety[1] = 0;
  const EpisodeSummary sum = summarize(s, rec);
  EXPECT_EQ(sum.vehicles[0].filter_changes, 3);
  EXPECT_EQ(sum.vehicles[1].filter_changes, 0);
  EXPECT_EQ(sum.filter_changes, 3);
  ASSERT_EQ(sum.vehicles[0].safety_actions.size(), static_cast<std::size_t>(kSafetyActions));
  EXPECT_EQ(sum.vehicles[0].safety_actions[0], 57);  // 60 steps, 3 replaced
  EXPECT_EQ(sum.vehicles[0].safety_actions[1], 2);
  EXPECT_EQ(sum.vehicles[0].safety_actions[4], 1);
  EXPECT_EQ(sum.vehicles[1].safety_actions[0], 1);
  const fs::path file = test_dir("filter_summary") / "summary.json";
  write_summary_json(file.string(), sum);
  std::ifstream in(file);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["filter_changes"], 3);
  EXPECT_EQ(j["vehicles"][0]["filter_changes"], 3);
  EXPECT_EQ(j["vehicles"][0]["filter_actions"]["turn"], 2);
  EXPECT_EQ(j["vehicles"][0]["filter_actions"]["brake"], 1);
  EXPECT_EQ(j["vehicles"][1]["filter_actions"]["kept"], 1);
}

TEST(Trajectory, EveryRowIsOnDiskAfterWrite) {
  const Scenario s = two_cars();
  const fs::path file = test_dir("flush") / "trajectory.csv";
  TrajectoryWriter w(file.string(), s);
  const EpisodeRecord rec = crossing_record(s);
  for (int k = 0; k < 5; ++k) {
    w.write(rec.steps[k]);
    std::ifstream in(file);  // read while the writer is still open
    int lines = 0;
    for (std::string l; std::getline(in, l);) ++lines;
    EXPECT_EQ(lines, k + 2);
  }
}

// A full disk in the middle of a row (here a file size limit, which fails a
// write the same way): the writer says why, cuts the file back to its last
// whole row, and refuses every later row; what was recorded stays valid.
TEST(Trajectory, AFailedWriteLeavesTheLastWholeRow) {
  const Scenario s = two_cars();
  const fs::path file = test_dir("full") / "trajectory.csv";
  const EpisodeRecord rec = crossing_record(s);
  std::uintmax_t two_rows = 0;
  {
    TrajectoryWriter probe(file.string(), s);
    probe.write(rec.steps[0]);
    probe.write(rec.steps[1]);
    two_rows = fs::file_size(file);
  }
  std::signal(SIGXFSZ, SIG_IGN);  // a write past the limit fails with EFBIG instead
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  rlimit small = old;
  small.rlim_cur = static_cast<rlim_t>(two_rows + 40);  // the third row is cut off
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  int written = 0;
  {
    TrajectoryWriter w(file.string(), s);
    try {
      for (; written < 5; ++written) w.write(rec.steps[written]);
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
    EXPECT_EQ(w.rows(), 2);
    EXPECT_THROW(w.write(rec.steps[3]), std::runtime_error);
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, SIG_DFL);
  EXPECT_EQ(written, 2);
  EXPECT_THAT(error, HasSubstr("File too large"));
  EXPECT_THAT(error, HasSubstr("step 2"));
  EXPECT_THAT(error, HasSubstr("2 steps on disk"));
  EXPECT_EQ(fs::file_size(file), two_rows);  // no part of the third row
}

TEST(Trajectory, UnwritablePathNamesThePath) {
  const std::string bad = "/nonexistent-dir-og/trajectory.csv";
  try {
    TrajectoryWriter w(bad, two_cars());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(bad));
  }
}

// The bytes and modification time of a file, to show a run left it alone.
struct Untouched {
  std::string bytes;
  fs::file_time_type mtime;
  explicit Untouched(const fs::path& p) : mtime(fs::last_write_time(p)) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    bytes = s.str();
  }
  bool operator==(const Untouched& o) const { return bytes == o.bytes && mtime == o.mtime; }
};

// A record name that is a symbolic link (planted in --out) is refused,
// naming the path, by every writer of the record; the link's target keeps
// its bytes and its modification time.
TEST(RecordFiles, EveryWriterRefusesASymlinkedNameAndLeavesItsTarget) {
  const Scenario s = two_cars();
  const fs::path dir = test_dir("symlinks");
  const fs::path victim = dir / "victim";
  std::ofstream(victim) << std::string(51716, 'v');
  const Untouched before(victim);
  auto link = [&](const std::string& name) {
    fs::create_symlink(victim, dir / name);
    return (dir / name).string();
  };
  const std::string traj = link("trajectory.csv");
  try {
    TrajectoryWriter w(traj, s);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + traj + "' is a symbolic link"));
  }
  const std::string summary = link("summary.json");
  try {
    write_summary_json(summary, summarize(s, crossing_record(s)));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + summary + "' is a symbolic link"));
  }
  const std::string png = link("episode.png");
  std::string error;
  EXPECT_FALSE(plot_episode(png, s, crossing_record(s), &error));
  EXPECT_THAT(error, HasSubstr("'" + png + "' is a symbolic link"));
  EXPECT_TRUE(Untouched(victim) == before);
  for (const std::string& name : {traj, summary, png}) EXPECT_TRUE(fs::is_symlink(name));
}

// Before a run, every record name is looked at: each one a link is refused
// (naming it) with nothing written; the folder itself may be a link.
TEST(RecordFiles, PrepareRecordDirRefusesEachSymlinkedNameAndAcceptsALinkedFolder) {
  const fs::path dir = test_dir("prepare");
  const fs::path victim = dir / "victim";
  std::ofstream(victim) << "keep\n";
  const Untouched before(victim);
  for (const std::string& name : record_file_names()) {
    const fs::path out = dir / ("out-" + name);
    fs::create_directories(out);
    fs::create_symlink(victim, out / name);
    try {
      prepare_record_dir(out.string());
      ADD_FAILURE() << name << ": no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(e.what(), HasSubstr((out / name).string() + "' is a symbolic link")) << name;
    }
  }
  EXPECT_TRUE(Untouched(victim) == before);
  // a linked folder, and a folder not there yet
  fs::create_directories(dir / "real");
  fs::create_directory_symlink(dir / "real", dir / "linked");
  EXPECT_NO_THROW(prepare_record_dir((dir / "linked").string()));
  EXPECT_NO_THROW(prepare_record_dir((dir / "new" / "deeper").string()));
  EXPECT_TRUE(fs::is_directory(dir / "new" / "deeper"));
  EXPECT_TRUE(fs::is_empty(dir / "real"));  // the write check leaves nothing behind
}

// A record name that is a hard link to another file (a regular file, so an
// earlier run's record as far as the name goes) is replaced: the other
// file is not truncated or written.
TEST(RecordFiles, AnEarlierFileIsReplacedNotWrittenInto) {
  const Scenario s = two_cars();
  const fs::path dir = test_dir("hardlink");
  const fs::path victim = dir / "victim";
  std::ofstream(victim) << std::string(51716, 'v');
  const Untouched before(victim);
  fs::create_hard_link(victim, dir / "trajectory.csv");
  fs::create_hard_link(victim, dir / "summary.json");
  {
    TrajectoryWriter w((dir / "trajectory.csv").string(), s);
    w.write(crossing_record(s).steps[0]);
  }
  write_summary_json((dir / "summary.json").string(), summarize(s, crossing_record(s)));
  EXPECT_TRUE(Untouched(victim) == before);
  EXPECT_EQ(fs::hard_link_count(victim), 1u);
  EXPECT_EQ(read_trajectory((dir / "trajectory.csv").string(), s).steps.size(), 1u);
}

// read_trajectory's bound: kMaxSteps rows of cells as long as the writer's
// longest; a file one byte over it is refused before it is read.
TEST(Trajectory, ReaderRefusesAFileLargerThanAnyWriterMakes) {
  const Scenario s = two_cars();
  const fs::path dir = test_dir("reader_bound");
  // the writer's longest cells fit kMaxTrajectoryCellBytes
  StepRecord r = crossing_record(s).steps[0];
  r.step = kMaxSteps - 1;
  r.t = -1.2345678901234567e-308;
  for (auto& x : r.x) x.setConstant(-std::numeric_limits<double>::max());
  for (auto& u : r.u) u.setConstant(-1.2345678901234567e-300);
  for (auto& z : r.z) z.setConstant(-std::numeric_limits<double>::denorm_min());
  r.lambda = {-1.2345678901234567e-308, -1.2345678901234567e-308};
  r.poi = r.lambda;
  r.safety = {255, 255};
  {
    TrajectoryWriter w((dir / "trajectory.csv").string(), s);
    w.write(r);
  }
  std::ifstream in(dir / "trajectory.csv");
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  for (const std::string& cell : split(row))
    EXPECT_LE(cell.size(), kMaxTrajectoryCellBytes) << cell;
  const std::uintmax_t bound = max_trajectory_bytes(s);
  EXPECT_GE(bound, header.size() + 1 + static_cast<std::uintmax_t>(kMaxSteps) * (row.size() + 1));
  // one byte over: refused by its size (a sparse file, nothing read)
  const fs::path big = dir / "big.csv";
  std::ofstream(big) << header << '\n';
  fs::resize_file(big, bound + 1);
  try {
    read_trajectory(big.string(), s);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("trajectory '" + big.string() + "' is " +
                                    std::to_string(bound + 1) + " bytes"));
    EXPECT_THAT(e.what(), HasSubstr("more than the " + std::to_string(bound) + " bytes"));
  }
}

TEST(Trajectory, RejectsRowsThatDoNotMatchTheScenario) {
  const Scenario s = two_cars();
  TrajectoryWriter w((test_dir("mismatch") / "t.csv").string(), s);
  StepRecord r = crossing_record(s).steps[0];
  r.z[1] = Eigen::VectorXd::Zero(3);
  EXPECT_THROW(w.write(r), std::invalid_argument);
  r.x.pop_back();
  EXPECT_THROW(w.write(r), std::invalid_argument);
}

// ---------------------------------------------------------------------------
// summarize

TEST(Summary, ACrossingGivesTheBoothsTheClosestApproachAndTheRoadDeparture) {
  const Scenario s = two_cars();
  const EpisodeRecord rec = crossing_record(s);
  const EpisodeSummary sum = summarize(s, rec);
  EXPECT_EQ(sum.scenario, "record_test");
  EXPECT_EQ(sum.steps, 60);
  EXPECT_EQ(sum.dt, 0.2);
  ASSERT_EQ(sum.vehicles.size(), 2u);
  // car 1 in the upper lane -> booth 1, car 2 in the lower lane -> booth 2
  ASSERT_TRUE(sum.vehicles[0].booth.has_value());
  ASSERT_TRUE(sum.vehicles[1].booth.has_value());
  EXPECT_EQ(*sum.vehicles[0].booth, 1);
  EXPECT_EQ(*sum.vehicles[1].booth, 2);
  EXPECT_EQ(sum.vehicles[0].policy, Policy::L1);
  EXPECT_EQ(sum.vehicles[1].policy, Policy::L0);
  // closest approach at step 10: dx = 3, dy = 7.2 - 5 = 2.2
  EXPECT_NEAR(sum.min_distance, std::sqrt(9.0 + 2.2 * 2.2), 1e-12);
  EXPECT_FALSE(sum.collision);
  // road departure of car 2 only
  EXPECT_FALSE(sum.vehicles[0].left_road);
  EXPECT_TRUE(sum.vehicles[1].left_road);
  EXPECT_TRUE(sum.road_departure);
  EXPECT_FALSE(sum.obstacle_entered);
  // both got past x = 85 by the end
  EXPECT_TRUE(sum.vehicles[0].passed);
  EXPECT_TRUE(sum.vehicles[1].passed);
  EXPECT_TRUE(sum.passed_all);
  // the first step past x = 85: car 1 at 2k (k = 43), car 2 at 2k - 3 (k = 45)
  EXPECT_EQ(sum.vehicles[0].passed_step, std::optional<int>(43));
  EXPECT_EQ(sum.vehicles[1].passed_step, std::optional<int>(45));
  EXPECT_EQ(sum.vehicles[0].final_state, VehState(120.0, 7.2, 0.0, 10.0));
  // opinions
  ASSERT_TRUE(sum.vehicles[0].opinion_formed_step.has_value());
  EXPECT_EQ(*sum.vehicles[0].opinion_formed_step, 22);
  EXPECT_FALSE(sum.vehicles[1].opinion_formed_step.has_value());
  // plan_ms = 1..60
  EXPECT_DOUBLE_EQ(sum.step_ms_median, 30.5);
  EXPECT_DOUBLE_EQ(sum.step_ms_p99, 60.0);
  EXPECT_DOUBLE_EQ(sum.step_ms_max, 60.0);
  EXPECT_FALSE(sum.partial);
}

TEST(Summary, CarsCloserThanTheCollisionDistanceAreACollision) {
  const Scenario s = two_cars();
  EpisodeRecord rec = crossing_record(s);
  // step 20: car 2 right beside car 1, 1 m back and 1 m below
  rec.steps[20].x[1] = VehState(rec.steps[20].x[0](PX) - 1.0, 6.2, 0.0, 10.0);
  const EpisodeSummary sum = summarize(s, rec);
  EXPECT_NEAR(sum.min_distance, std::sqrt(2.0), 1e-12);
  EXPECT_TRUE(sum.collision);  // < collision_distance 2.5
}

TEST(Summary, FinalStateCountsForDistanceAndPassing) {
  const Scenario s = two_cars();
  EpisodeRecord rec = crossing_record(s);
  rec.final_state[1] = VehState(118.0, 7.2, 0.0, 10.0);  // 2 m behind car 1, same lane
  const EpisodeSummary sum = summarize(s, rec);
  EXPECT_NEAR(sum.min_distance, 2.0, 1e-12);
  EXPECT_TRUE(sum.collision);
}

TEST(Summary, CarThatNeverCrossesHasNoBooth) {
  const Scenario s = two_cars();
  EpisodeRecord rec = crossing_record(s);
  for (StepRecord& r : rec.steps) r.x[1](PX) = std::min(r.x[1](PX), 40.0);  // stalls at x = 40
  rec.final_state[1](PX) = 40.0;
  rec.partial = true;
  const EpisodeSummary sum = summarize(s, rec);
  EXPECT_FALSE(sum.vehicles[1].booth.has_value());
  EXPECT_FALSE(sum.vehicles[1].passed);
  EXPECT_FALSE(sum.vehicles[1].passed_step.has_value());
  EXPECT_TRUE(sum.vehicles[0].passed);
  EXPECT_FALSE(sum.passed_all);
  EXPECT_TRUE(sum.partial);
}

TEST(Summary, PassingOnlyInTheFinalStateIsTheStepAfterTheLast) {
  const Scenario s = two_cars();
  EpisodeRecord rec = crossing_record(s);
  for (StepRecord& r : rec.steps) r.x[1](PX) = std::min(r.x[1](PX), 80.0);
  rec.final_state[1](PX) = 86.0;  // past pass_x only after the last recorded step (59)
  const EpisodeSummary sum = summarize(s, rec);
  EXPECT_EQ(sum.vehicles[1].passed_step, std::optional<int>(60));
}

TEST(Summary, BoothIsTheMajorityLane) {
  const Scenario s = two_cars();
  EpisodeRecord rec = crossing_record(s);
  // car 1 briefly dips towards the lower lane inside the station range
  rec.steps[27].x[0](PY) = 1.0;  // px = 54
  rec.steps[28].x[0](PY) = 1.0;
  const EpisodeSummary sum = summarize(s, rec);
  EXPECT_EQ(*sum.vehicles[0].booth, 1);
  EXPECT_TRUE(sum.vehicles[0].entered_obstacle);  // y = 1 at x = 54: inside a circle
  EXPECT_TRUE(sum.obstacle_entered);
  EXPECT_FALSE(sum.vehicles[1].entered_obstacle);
}

TEST(Summary, OneCarHasNoPairDistance) {
  const Scenario s = load_scenario_string(R"(name: one
dt: 0.2
steps: 2
geometry: {booth_y: [7, 0], obstacles: []}
costs: {d_prox: 7, px_lb: 30}
vehicles: [{x0: [0, 7, 0, 3], options: [{booth: 1, weight: 1}], z0: [0], policy: L0}]
)");
  EpisodeRecord rec;
  Eigen::VectorXd z(1);
  z << 0.0;
  rec.steps.push_back(make_row(0, s.dt, {VehState(0, 7, 0, 3)}, {z}));
  rec.steps.push_back(make_row(1, s.dt, {VehState(0.6, 7, 0, 3)}, {z}));
  const EpisodeSummary sum = summarize(s, rec);
  EXPECT_EQ(sum.min_distance, kNoPairDistance);
  EXPECT_FALSE(sum.collision);
  // a single option has softmax 1: formed from the first step
  EXPECT_EQ(sum.vehicles[0].opinion_formed_step, 0);
  // no final state recorded: the last step's state is the final one
  EXPECT_EQ(sum.vehicles[0].final_state, VehState(0.6, 7, 0, 3));
}

// ---------------------------------------------------------------------------
// summary.json

TEST(SummaryJson, HasEveryKey) {
  const Scenario s = two_cars();
  EpisodeRecord rec = crossing_record(s);
  for (StepRecord& r : rec.steps) r.x[1](PX) = std::min(r.x[1](PX), 40.0);
  rec.final_state[1](PX) = 40.0;
  EpisodeSummary sum = summarize(s, rec);
  sum.extra_counters = {{"dds_samples_lost", 3.0}, {"late_commands", 0.0}};
  const fs::path dir = test_dir("json");
  const fs::path file = dir / "summary.json";
  {
    std::ofstream old(file);
    old << "stale";
  }
  write_summary_json(file.string(), sum);

  std::ifstream in(file);
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key :
       {"scenario", "steps", "dt", "vehicles", "min_distance", "collision", "road_departure",
        "obstacle_entered", "passed_all", "opinion_formed_step", "step_time_ms", "partial"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["scenario"], "record_test");
  EXPECT_EQ(j["steps"], 60);
  EXPECT_DOUBLE_EQ(j["dt"].get<double>(), 0.2);
  ASSERT_EQ(j["vehicles"].size(), 2u);
  for (const auto& v : j["vehicles"]) {
    for (const char* key : {"booth", "final_state", "policy", "passed", "passed_step",
                            "entered_obstacle", "left_road"}) {
      EXPECT_TRUE(v.contains(key)) << key;
    }
    EXPECT_EQ(v["final_state"].size(), 4u);
  }
  EXPECT_EQ(j["vehicles"][0]["booth"], 1);
  EXPECT_TRUE(j["vehicles"][1]["booth"].is_null());  // never crossed the station
  EXPECT_EQ(j["vehicles"][0]["policy"], "L1");
  EXPECT_EQ(j["vehicles"][1]["policy"], "L0");
  EXPECT_EQ(j["vehicles"][1]["passed"], false);
  EXPECT_TRUE(j["vehicles"][1]["passed_step"].is_null());
  EXPECT_EQ(j["vehicles"][0]["passed_step"], sum.vehicles[0].passed_step.value());
  EXPECT_EQ(j["vehicles"][1]["left_road"], true);
  EXPECT_DOUBLE_EQ(j["vehicles"][0]["final_state"][0].get<double>(), 120.0);
  EXPECT_EQ(j["opinion_formed_step"][0], 22);
  EXPECT_TRUE(j["opinion_formed_step"][1].is_null());
  EXPECT_EQ(j["passed_all"], false);
  EXPECT_EQ(j["collision"], false);
  EXPECT_EQ(j["road_departure"], true);
  EXPECT_DOUBLE_EQ(j["step_time_ms"]["median"].get<double>(), 30.5);
  EXPECT_DOUBLE_EQ(j["step_time_ms"]["p99"].get<double>(), 60.0);
  EXPECT_DOUBLE_EQ(j["step_time_ms"]["max"].get<double>(), 60.0);
  EXPECT_EQ(j["partial"], false);
  EXPECT_DOUBLE_EQ(j["dds_samples_lost"].get<double>(), 3.0);
  EXPECT_TRUE(j.contains("late_commands"));

  // atomic write: the temporary is gone, only summary.json remains
  EXPECT_FALSE(fs::exists(dir / "summary.json.tmp"));
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
}

TEST(SummaryJson, ExtraCounterMayNotShadowAField) {
  EpisodeSummary sum = summarize(two_cars(), crossing_record(two_cars()));
  sum.extra_counters = {{"collision", 1.0}};
  const fs::path dir = test_dir("json_clash");
  EXPECT_THROW(write_summary_json((dir / "summary.json").string(), sum), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "summary.json.tmp"));
}

TEST(SummaryJson, UnwritablePathThrows) {
  const EpisodeSummary sum = summarize(two_cars(), crossing_record(two_cars()));
  EXPECT_THROW(write_summary_json("/nonexistent-dir-og/summary.json", sum), std::runtime_error);
}

// ---------------------------------------------------------------------------
// episode.png

// A two-car episode that looks like the paper's: both cars drive to their
// booths along smooth paths, the opinions form after the lane costs switch on.
EpisodeRecord synthetic_episode(const Scenario& s) {
  EpisodeRecord rec;
  const int steps = 130;
  for (int k = 0; k < steps; ++k) {
    const double t = k * s.dt;
    const double x1 = 3.0 * t, x2 = 5.0 + 3.0 * t;
    // smooth lane changes towards y = 7 (car 1) and y = 0 (car 2) between x = 25 and 45
    auto blend = [](double x) { return 0.5 * (1.0 + std::tanh((x - 35.0) / 5.0)); };
    const double y1 = 5.0 + 2.0 * blend(x1), y2 = 2.0 - 2.0 * blend(x2);
    const double phi1 = 2.0 * (1.0 - std::pow(std::tanh((x1 - 35.0) / 5.0), 2)) / 10.0;
    const double phi2 = -2.0 * (1.0 - std::pow(std::tanh((x2 - 35.0) / 5.0), 2)) / 10.0;
    const double s1 = std::tanh(std::max(0.0, t - 9.0)), s2 = std::tanh(std::max(0.0, t - 7.0));
    Eigen::VectorXd z1(2), z2(2);
    z1 << 0.01 + 1.5 * s1, -0.01 - 1.5 * s1;
    z2 << -0.01 - 1.5 * s2, 0.01 + 1.5 * s2;
    StepRecord r = make_row(
        k, s.dt, {VehState(x1, y1, std::atan(phi1), 3.0), VehState(x2, y2, std::atan(phi2), 3.0)},
        {z1, z2});
    r.lambda = {3.0 * std::exp(-std::pow(t - 9.0, 2) / 4.0),
                4.0 * std::exp(-std::pow(t - 7.0, 2) / 3.0)};
    r.poi = {1.0 + 5.0 * std::exp(-std::pow(t - 8.5, 2) / 3.0),
             1.0 + 6.0 * std::exp(-std::pow(t - 6.5, 2) / 2.0)};
    r.plan_ms = 20.0;
    rec.steps.push_back(r);
  }
  rec.final_state = {VehState(3.0 * steps * s.dt, 7.0, 0.0, 3.0),
                     VehState(5.0 + 3.0 * steps * s.dt, 0.0, 0.0, 3.0)};
  return rec;
}

TEST(Plot, WritesAPngAndRemovesItsTemporaryFiles) {
  if (!gnuplot_available()) GTEST_SKIP() << "gnuplot not found: episode.png cannot be drawn";
  const Scenario s = load_shipped("e1_homogeneous.yaml");
  const fs::path dir = test_dir("plot");
  const fs::path png = dir / "episode.png";
  std::string error;
  ASSERT_TRUE(plot_episode(png.string(), s, synthetic_episode(s), &error)) << error;
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 10000u);
  std::ifstream in(png, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // the temporary directory with the script and data is gone
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST(Plot, DrawsAThreeCarEpisode) {
  if (!gnuplot_available()) GTEST_SKIP() << "gnuplot not found: episode.png cannot be drawn";
  const Scenario s = load_shipped("three_cars.yaml");
  EpisodeRecord rec;
  for (int k = 0; k < 50; ++k) {
    std::vector<VehState> x;
    std::vector<Eigen::VectorXd> z;
    for (int i = 0; i < 3; ++i) {
      x.push_back(s.vehicles[i].x0 + VehState(0.6 * k, 0, 0, 0));
      z.push_back(Eigen::Map<const Eigen::VectorXd>(s.vehicles[i].z0.data(), 3) * (1.0 + k));
    }
    rec.steps.push_back(make_row(k, s.dt, x, z));
  }
  const fs::path png = test_dir("plot3") / "episode.png";
  std::string error;
  EXPECT_TRUE(plot_episode(png.string(), s, rec, &error)) << error;
  EXPECT_GT(fs::file_size(png), 0u);
}

TEST(Plot, FailureReturnsFalseAndNeverThrows) {
  const Scenario s = two_cars();
  std::string error;
  bool ok = true;
  EXPECT_NO_THROW(
      ok = plot_episode("/nonexistent-dir-og/episode.png", s, crossing_record(s), &error));
  EXPECT_FALSE(ok);
  EXPECT_FALSE(error.empty());
  EXPECT_NO_THROW(
      ok = plot_episode((test_dir("plot_empty") / "e.png").string(), s, EpisodeRecord{}, &error));
  EXPECT_FALSE(ok);
}

}  // namespace
TEST(Summary, GrazingALaneEdgeIsNotAnEntry) {
  const Scenario s = two_cars();
  EpisodeRecord rec = crossing_record(s);
  // the circle centred at (53.5, 3.5), radius 3.5: py = 6.9 at px = 53.5 is
  // 0.1 m inside, within the 0.25 m tolerance; py = 6.5 is 0.5 m inside
  rec.steps[27].x[0] = VehState(53.5, 6.9, 0.0, 3.0);
  EpisodeSummary sum = summarize(s, rec);
  EXPECT_FALSE(sum.vehicles[0].entered_obstacle);
  EXPECT_NEAR(sum.vehicles[0].max_penetration, 0.1, 1e-9);
  rec.steps[27].x[0] = VehState(53.5, 6.5, 0.0, 3.0);
  sum = summarize(s, rec);
  EXPECT_TRUE(sum.vehicles[0].entered_obstacle);
  EXPECT_NEAR(sum.vehicles[0].max_penetration, 0.5, 1e-9);
}

}  // namespace og
