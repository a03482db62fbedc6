// The episode record: trajectory.csv, the episode summary and summary.json.
#include "record/record.hpp"

#include "opinion/softmax.hpp"
#include "planning/reachability.hpp"
#include "planning/safety_filter.hpp"
#include "util/stats.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

namespace og {
namespace {

// Full precision, so a value read back from the CSV is the same double.
void append_number(std::string& line, double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  line += buf;
}

// Index of the booth lane whose centre is nearest to py (ties: lowest index).
int nearest_booth(const Geometry& g, double py) {
  int best = 0;
  for (int b = 1; b < static_cast<int>(g.booth_y.size()); ++b) {
    if (std::abs(py - g.booth_y[b]) < std::abs(py - g.booth_y[best])) best = b;
  }
  return best;
}

}  // namespace

// The booth the car's opinion favoured when it came to the station, and,
// where the car took another, why: the favoured booth's lane was out of
// reach (planning/reachability.hpp, with planner.reach_margin of slack) from
// some step of the approach on, or it was reachable and the planners still
// took another.
static void opinion_and_booth(const Scenario& s, const EpisodeRecord& r, int i, VehicleOutcome& o) {
  const Geometry& g = s.geometry;
  const VehicleSpec& car = s.vehicles[i];
  int at = -1;
  for (std::size_t k = 0; k < r.steps.size(); ++k) {
    if (static_cast<int>(r.steps[k].x.size()) > i && r.steps[k].x[i](PX) >= g.station_x_min) {
      at = static_cast<int>(k);
      break;
    }
  }
  if (at < 0 || static_cast<int>(r.steps[at].z.size()) <= i) return;
  const Eigen::VectorXd& z = r.steps[at].z[i];
  if (z.size() != static_cast<Eigen::Index>(car.options.size()) || !z.allFinite()) return;
  Eigen::Index best = 0;
  z.maxCoeff(&best);
  const int lane = car.options[best].booth;
  o.opinion_booth = lane + 1;
  if (!o.booth || *o.booth == *o.opinion_booth) return;
  const std::vector<Circle> circles = g.all_circles();
  const VehicleParams& p = car.dynamics;
  int lost = -1;  // the first step from which the lane stayed out of reach
  for (int k = 0; k <= at; ++k) {
    const bool ok = lane_reachable(p, r.steps[k].x[i], g.booth_y[lane], circles, s.planner.reach,
                                   s.planner.reach.margin, s.dt);
    if (ok) {
      lost = -1;
    } else if (lost < 0) {
      lost = k;
    }
  }
  o.booth_reason =
      lost >= 0 ? "booth " + std::to_string(lane + 1) + " out of reach from step " +
                      std::to_string(lost) + " (planner.reach_margin)"
                : "booth " + std::to_string(lane + 1) + " in reach; the planners took another";
}

// ---------------------------------------------------------------------------
// trajectory.csv

std::vector<std::string> trajectory_columns(const Scenario& s) {
  std::vector<std::string> cols = {"step", "t"};
  static const char* const kVehicleFields[] = {"px", "py", "phi", "v", "a", "delta"};
  for (int i = 0; i < s.num_vehicles(); ++i) {
    const std::string car = "car" + std::to_string(i + 1) + "_";
    for (const char* f : kVehicleFields) cols.push_back(car + f);
  }
  for (int i = 0; i < s.num_vehicles(); ++i) {
    const std::string agent = "agent" + std::to_string(i + 1) + "_";
    const auto m = s.vehicles[i].options.size();
    for (std::size_t j = 0; j < m; ++j) cols.push_back(agent + "z" + std::to_string(j + 1));
    cols.push_back(agent + "lambda");
    cols.push_back(agent + "poi");
  }
  for (int i = 0; i < s.num_vehicles(); ++i)
    cols.push_back("car" + std::to_string(i + 1) + "_filter");
  return cols;
}

std::vector<std::string> record_file_names() {
  return {"trajectory.csv", "summary.json",  "summary.json.tmp", "episode.png",
          "sweep.csv",      "sweep.csv.tmp", ".og_write_check"};
}

void prepare_record_dir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw FileError("cannot create the record folder '" + dir + "': " + ec.message());
  const fs::path d(dir);
  for (const std::string& name : record_file_names()) refuse_symlink((d / name).string());
  // a file can be made here (said now, not after an episode has run)
  const std::string probe = (d / ".og_write_check").string();
  NewFile f = NewFile::create(probe);
  f.close();
  ::unlink(probe.c_str());
}

TrajectoryWriter::TrajectoryWriter(const std::string& path, const Scenario& s)
    : path_(path), vehicles_(s.num_vehicles()) {
  for (const VehicleSpec& v : s.vehicles) options_.push_back(static_cast<int>(v.options.size()));
  try {
    out_ = NewFile::create(path);
  } catch (const FileError& e) {
    throw std::runtime_error(std::string("cannot open trajectory file for writing: ") + e.what());
  }
  std::string header;
  for (const std::string& c : trajectory_columns(s)) {
    if (!header.empty()) header += ',';
    header += c;
  }
  header += '\n';
  errno = 0;
  if (!out_.write_all(header)) fail("its header");
  good_bytes_ = header.size();
}

void TrajectoryWriter::fail(const std::string& what) {
  const int err = errno;
  failed_ = true;
  // a part of a row may have reached the disk: cut the file back to its
  // last whole row (shrinking needs no space), so what was recorded stays
  // valid; by its descriptor, so only the file this writer made is cut
  out_.truncate(good_bytes_);
  out_.close();
  throw std::runtime_error("cannot write " + what + " to trajectory file '" + path_ + "': " +
                           errno_text(err) + " (" + std::to_string(rows_) + " steps on disk)");
}

void TrajectoryWriter::write(const StepRecord& row) {
  // A row that does not match the scenario is a bug in the caller: refuse it
  // rather than write a CSV whose columns do not line up.
  const auto n = static_cast<std::size_t>(vehicles_);
  if (row.x.size() != n || row.u.size() != n || row.z.size() != n || row.lambda.size() != n ||
      row.poi.size() != n || (!row.safety.empty() && row.safety.size() != n)) {
    throw std::invalid_argument("trajectory '" + path_ + "': step " + std::to_string(row.step) +
                                " does not have one state, control, opinion, attention and PoI "
                                "per vehicle (" +
                                std::to_string(vehicles_) + " vehicles)");
  }
  std::string line = std::to_string(row.step);
  line += ',';
  append_number(line, row.t);
  for (std::size_t i = 0; i < n; ++i) {
    for (int k = 0; k < kNx; ++k) {
      line += ',';
      append_number(line, row.x[i](k));
    }
    for (int k = 0; k < kNu; ++k) {
      line += ',';
      append_number(line, row.u[i](k));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (row.z[i].size() != options_[i]) {
      throw std::invalid_argument("trajectory '" + path_ + "': step " + std::to_string(row.step) +
                                  ": agent " + std::to_string(i + 1) + " has " +
                                  std::to_string(row.z[i].size()) + " opinion entries, expected " +
                                  std::to_string(options_[i]));
    }
    for (Eigen::Index j = 0; j < row.z[i].size(); ++j) {
      line += ',';
      append_number(line, row.z[i](j));
    }
    line += ',';
    append_number(line, row.lambda[i]);
    line += ',';
    append_number(line, row.poi[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    line += ',';
    line += std::to_string(row.safety.empty() ? -1 : row.safety[i]);
  }
  line += '\n';
  if (failed_) {
    throw std::runtime_error("trajectory file '" + path_ + "' failed before (" +
                             std::to_string(rows_) + " steps on disk)");
  }
  errno = 0;
  if (!out_.write_all(line)) fail("step " + std::to_string(row.step));
  good_bytes_ += line.size();
  ++rows_;
}

std::uintmax_t max_trajectory_bytes(const Scenario& s) {
  const std::vector<std::string> cols = trajectory_columns(s);
  std::uintmax_t header = 0;
  for (const std::string& c : cols) header += c.size() + 1;
  // a row: its cells, the commas between them and a CR LF
  const std::uintmax_t row = cols.size() * (kMaxTrajectoryCellBytes + 1) + 2;
  return header + 1 + static_cast<std::uintmax_t>(kMaxSteps) * row;
}

EpisodeRecord read_trajectory(const std::string& path, const Scenario& s) {
  // bounded before it is read: a file no writer of s makes is not parsed
  std::istringstream in(read_file_bounded(path, max_trajectory_bytes(s), "trajectory"));
  const std::vector<std::string> cols = trajectory_columns(s);
  std::string expected;
  for (const std::string& c : cols) expected += (expected.empty() ? "" : ",") + c;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error("trajectory file '" + path + "' is empty");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line != expected) {
    throw std::runtime_error(
        "trajectory file '" + path + "': its header is not that of scenario '" + s.name + "' (" +
        std::to_string(s.num_vehicles()) + " vehicles; a record of another scenario?)");
  }
  const int n = s.num_vehicles();
  EpisodeRecord rec;
  std::vector<double> cells;
  for (int lineno = 2; std::getline(in, line); ++lineno) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    auto bad = [&](const std::string& why) {
      return std::runtime_error("trajectory file '" + path + "' line " + std::to_string(lineno) +
                                ": " + why);
    };
    if (static_cast<int>(rec.steps.size()) >= kMaxSteps) throw bad("more than kMaxSteps rows");
    cells.clear();
    const char* p = line.c_str();
    for (;;) {
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(p, &end);
      if (end == p || (errno == ERANGE && std::abs(v) > 1.0) || !std::isfinite(v) ||
          (*end != ',' && *end != '\0')) {
        throw bad("cell " + std::to_string(cells.size() + 1) + " is not a finite number");
      }
      cells.push_back(v);
      if (*end == '\0') break;
      p = end + 1;
    }
    if (cells.size() != cols.size()) {
      throw bad(std::to_string(cells.size()) + " cells, the header has " +
                std::to_string(cols.size()));
    }
    StepRecord r;
    std::size_t c = 0;
    const double step = cells[c++];
    if (step < 0 || step > kMaxSteps || step != std::floor(step)) throw bad("step is not a step");
    r.step = static_cast<int>(step);
    r.t = cells[c++];
    r.x.resize(n);
    r.u.resize(n);
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < kNx; ++k) r.x[i](k) = cells[c++];
      for (int k = 0; k < kNu; ++k) r.u[i](k) = cells[c++];
    }
    for (int i = 0; i < n; ++i) {
      const auto m = static_cast<Eigen::Index>(s.vehicles[i].options.size());
      r.z.emplace_back(m);
      for (Eigen::Index j = 0; j < m; ++j) r.z.back()(j) = cells[c++];
      r.lambda.push_back(cells[c++]);
      r.poi.push_back(cells[c++]);
    }
    for (int i = 0; i < n; ++i) r.safety.push_back(static_cast<int>(cells[c++]));
    rec.steps.push_back(std::move(r));
  }
  return rec;
}

// ---------------------------------------------------------------------------
// Summary

EpisodeSummary summarize(const Scenario& s, const EpisodeRecord& r) {
  const int n = s.num_vehicles();
  const Geometry& g = s.geometry;
  for (const StepRecord& row : r.steps) {
    if (static_cast<int>(row.x.size()) != n) {
      throw std::invalid_argument("summarize: step " + std::to_string(row.step) + " has " +
                                  std::to_string(row.x.size()) + " vehicle states, expected " +
                                  std::to_string(n));
    }
  }
  if (!r.final_state.empty() && static_cast<int>(r.final_state.size()) != n) {
    throw std::invalid_argument("summarize: final_state has " +
                                std::to_string(r.final_state.size()) + " entries, expected " +
                                std::to_string(n));
  }

  // The joint states the checks run over: every recorded step, then the state
  // after the last step (when the record has it).
  std::vector<const std::vector<VehState>*> states;
  for (const StepRecord& row : r.steps) states.push_back(&row.x);
  if (!r.final_state.empty()) states.push_back(&r.final_state);

  EpisodeSummary sum;
  sum.scenario = s.name;
  sum.steps = static_cast<int>(r.steps.size());
  sum.dt = s.dt;
  sum.partial = r.partial;
  sum.min_distance = kNoPairDistance;

  const std::vector<Circle> circles = g.all_circles();
  const int booths = static_cast<int>(g.booth_y.size());
  std::vector<std::vector<int>> booth_votes(n, std::vector<int>(std::max(booths, 1), 0));
  sum.vehicles.resize(n);
  for (int i = 0; i < n; ++i) {
    VehicleOutcome& o = sum.vehicles[i];
    o.policy = s.vehicles[i].policy;
    // With nothing recorded the car is where it started.
    o.final_state = states.empty() ? s.vehicles[i].x0 : (*states.back())[i];
  }

  for (std::size_t k = 0; k < states.size(); ++k) {
    const std::vector<VehState>* xs = states[k];
    // the state's index: a recorded step's own number, or one past the last step
    const int at =
        k < r.steps.size() ? r.steps[k].step : (r.steps.empty() ? 0 : r.steps.back().step + 1);
    for (int i = 0; i < n; ++i) {
      const VehState& x = (*xs)[i];
      VehicleOutcome& o = sum.vehicles[i];
      if (!o.passed_step && x(PX) > g.pass_x) o.passed_step = at;
      if (x(PX) >= g.station_x_min && x(PX) <= g.station_x_max && booths > 0) {
        ++booth_votes[i][nearest_booth(g, x(PY))];
      }
      if (x(PY) < g.road_y_min || x(PY) > g.road_y_max) o.left_road = true;
      for (const Circle& c : circles) {
        const double depth = c.radius - std::hypot(x(PX) - c.cx, x(PY) - c.cy);
        o.max_penetration = std::max(o.max_penetration, depth);
        if (depth > g.obstacle_tolerance) o.entered_obstacle = true;
      }
      for (int j = i + 1; j < n; ++j) {
        const VehState& y = (*xs)[j];
        sum.min_distance = std::min(sum.min_distance, std::hypot(x(PX) - y(PX), x(PY) - y(PY)));
      }
    }
  }

  for (int i = 0; i < n; ++i) {
    VehicleOutcome& o = sum.vehicles[i];
    // majority of the steps in the station's x range; ties go to the lowest index
    const auto& votes = booth_votes[i];
    const auto best = std::max_element(votes.begin(), votes.end());
    if (*best > 0) o.booth = static_cast<int>(best - votes.begin()) + 1;
    o.passed = o.final_state(PX) > g.pass_x;

    for (const StepRecord& row : r.steps) {
      if (static_cast<int>(row.poi.size()) > i && row.poi[i] >= s.ginod.poi_cap) ++sum.poi_capped;
    }
    o.safety_actions.assign(kSafetyActions, 0);
    for (const StepRecord& row : r.steps) {
      const int a = static_cast<int>(row.safety.size()) > i ? row.safety[i] : -1;
      if (a < 0 || a >= kSafetyActions) continue;
      ++o.safety_actions[a];
      if (a > 0) ++o.filter_changes;
    }
    sum.filter_changes += o.filter_changes;
    opinion_and_booth(s, r, i, o);
    for (const StepRecord& row : r.steps) {
      if (static_cast<int>(row.z.size()) <= i || row.z[i].size() == 0) continue;
      if (softmax(row.z[i]).maxCoeff() > s.ginod.formed_threshold) {
        o.opinion_formed_step = row.step;
        break;
      }
    }
  }

  sum.collision = n >= 2 && sum.min_distance < s.collision_distance;
  sum.passed_all = n > 0;
  for (const VehicleOutcome& o : sum.vehicles) {
    sum.road_departure = sum.road_departure || o.left_road;
    sum.obstacle_entered = sum.obstacle_entered || o.entered_obstacle;
    sum.passed_all = sum.passed_all && o.passed;
  }

  std::vector<double> ms;
  for (const StepRecord& row : r.steps) ms.push_back(row.plan_ms);
  std::sort(ms.begin(), ms.end());
  sum.step_ms_median = median_of_sorted(ms);
  sum.step_ms_p99 = nearest_rank(ms, 0.99);
  sum.step_ms_max = ms.empty() ? 0.0 : ms.back();
  return sum;
}

// ---------------------------------------------------------------------------
// summary.json

void write_summary_json(const std::string& path, const EpisodeSummary& sum) {
  using nlohmann::json;
  json j;
  j["scenario"] = sum.scenario;
  j["steps"] = sum.steps;
  j["dt"] = sum.dt;
  json vehicles = json::array();
  json formed = json::array();
  for (const VehicleOutcome& o : sum.vehicles) {
    json v;
    v["booth"] = o.booth ? json(*o.booth) : json(nullptr);
    v["final_state"] = {o.final_state(PX), o.final_state(PY), o.final_state(PHI), o.final_state(V)};
    v["policy"] = to_string(o.policy);
    v["passed"] = o.passed;
    v["entered_obstacle"] = o.entered_obstacle;
    v["max_penetration"] = o.max_penetration;
    v["left_road"] = o.left_road;
    v["passed_step"] = o.passed_step ? json(*o.passed_step) : json(nullptr);
    v["filter_changes"] = o.filter_changes;
    json actions = json::object();
    for (int a = 0; a < static_cast<int>(o.safety_actions.size()); ++a) {
      actions[safety_action_name(static_cast<SafetyAction>(a))] = o.safety_actions[a];
    }
    v["filter_actions"] = std::move(actions);
    v["opinion_booth"] = o.opinion_booth ? json(*o.opinion_booth) : json(nullptr);
    v["booth_reason"] = o.booth_reason.empty() ? json(nullptr) : json(o.booth_reason);
    v["invalid_opinions"] = o.invalid_opinions;
    v["invalid_opinion_agent"] =
        o.invalid_opinion_agent.empty() ? json(nullptr) : json(o.invalid_opinion_agent);
    vehicles.push_back(std::move(v));
    formed.push_back(o.opinion_formed_step ? json(*o.opinion_formed_step) : json(nullptr));
  }
  j["vehicles"] = std::move(vehicles);
  j["min_distance"] = sum.min_distance;
  j["collision"] = sum.collision;
  j["road_departure"] = sum.road_departure;
  j["obstacle_entered"] = sum.obstacle_entered;
  j["passed_all"] = sum.passed_all;
  j["opinion_formed_step"] = std::move(formed);
  j["step_time_ms"] = {
      {"median", sum.step_ms_median}, {"p99", sum.step_ms_p99}, {"max", sum.step_ms_max}};
  j["poi_capped"] = sum.poi_capped;
  j["filter_changes"] = sum.filter_changes;
  j["partial"] = sum.partial;
  if (!sum.abort_reason.empty()) j["abort_reason"] = sum.abort_reason;
  std::set<std::string> seen;
  for (const auto& [name, value] : sum.extra_counters) {
    if (j.contains(name) || !seen.insert(name).second) {
      throw std::invalid_argument("summary '" + path + "': extra counter '" + name +
                                  "' clashes with another field");
    }
  }
  for (const auto& [name, value] : sum.extra_counters) {
    // counts stay integers in the file; non-finite values become null
    const bool integral =
        std::isfinite(value) && value == std::floor(value) && std::abs(value) < 9.0e15;
    j[name] = integral ? json(static_cast<long long>(value)) : json(value);
  }

  // Atomic: readers see the old file or the complete new one, never a part.
  write_file_replacing(path, j.dump(2) + '\n');
}

// ---------------------------------------------------------------------------
// Progress

std::string progress_line(const Scenario& s, const StepRecord& r) {
  std::string line;
  char buf[160];
  std::snprintf(buf, sizeof buf, "step %3d/%d t=%5.1fs", r.step + 1, s.steps, r.t);
  line += buf;
  for (std::size_t i = 0; i < r.x.size(); ++i) {
    const Eigen::VectorXd p = softmax(r.z[i]);
    std::snprintf(buf, sizeof buf, " | car%zu x=%5.1f y=%5.2f v=%4.2f P=", i + 1, r.x[i](PX),
                  r.x[i](PY), r.x[i](V));
    line += buf;
    for (int l = 0; l < p.size(); ++l) {
      std::snprintf(buf, sizeof buf, "%s%.2f", l ? "/" : "", p(l));
      line += buf;
    }
    std::snprintf(buf, sizeof buf, " lam=%.2f PoI=%.2f", r.lambda[i], r.poi[i]);
    line += buf;
  }
  std::snprintf(buf, sizeof buf, " | %.1f ms", r.plan_ms);
  return line + buf;
}

}  // namespace og
