#include "sim/sweep.hpp"

#include <atomic>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "util/files.hpp"

namespace og {

std::vector<SweepRow> run_sweep(const Scenario& base, std::uint64_t first, int count, int steps,
                                int jobs) {
  std::vector<SweepRow> rows(count);
  if (jobs <= 0) jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::atomic<int> next{0};
  // An episode that throws stops the sweep: the other workers finish the
  // episode they run, and the first failure is rethrown here (an exception
  // escaping a thread would end the process).
  std::atomic<bool> failed{false};
  std::mutex m;
  std::exception_ptr first_error;
  std::uint64_t failed_seed = 0;
  auto worker = [&] {
    for (int k = next++; k < count && !failed; k = next++) {
      const std::uint64_t seed = first + static_cast<std::uint64_t>(k);
      try {
        Scenario s = base;
        s.steps = steps;
        s.symmetry.seed = seed;
        Simulator sim(s);
        EpisodeResult r = sim.run();
        rows[k].seed = seed;
        rows[k].summary = std::move(r.summary);
        rows[k].fallbacks = r.fallbacks;
      } catch (...) {
        std::lock_guard<std::mutex> g(m);
        if (!first_error) {
          first_error = std::current_exception();
          failed_seed = seed;
        }
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < std::min(jobs, count); ++j) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (first_error) {
    try {
      std::rethrow_exception(first_error);
    } catch (const std::exception& e) {
      throw std::runtime_error("sweep: seed " + std::to_string(failed_seed) + ": " + e.what());
    }
  }
  return rows;
}

namespace {

std::string booth_str(const std::optional<int>& b) { return b ? std::to_string(*b) : ""; }

std::string assignment(const EpisodeSummary& s) {
  std::string a;
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    if (i) a += ',';
    a += s.vehicles[i].booth ? std::to_string(*s.vehicles[i].booth) : "-";
  }
  return "(" + a + ")";
}

}  // namespace

void write_sweep_csv(const std::string& path, const Scenario& s,
                     const std::vector<SweepRow>& rows) {
  std::ostringstream out;
  const int n = s.num_vehicles();
  out << "seed";
  for (int i = 0; i < n; ++i) out << ",booth_" << i + 1;
  out << ",min_distance,collision,obstacle_entered,road_departure,passed_all";
  for (int i = 0; i < n; ++i) out << ",formed_" << i + 1;
  for (int i = 0; i < n; ++i) out << ",passed_" << i + 1;
  out << ",fallbacks,filter_changes\n";
  char buf[64];
  for (const SweepRow& r : rows) {
    out << r.seed;
    for (const auto& v : r.summary.vehicles) out << ',' << booth_str(v.booth);
    std::snprintf(buf, sizeof buf, "%.6f", r.summary.min_distance);
    out << ',' << buf << ',' << r.summary.collision << ',' << r.summary.obstacle_entered << ','
        << r.summary.road_departure << ',' << r.summary.passed_all;
    for (const auto& v : r.summary.vehicles) {
      out << ',' << (v.opinion_formed_step ? std::to_string(*v.opinion_formed_step) : "");
    }
    for (const auto& v : r.summary.vehicles) {
      out << ',' << (v.passed_step ? std::to_string(*v.passed_step) : "");
    }
    out << ',' << r.fallbacks << ',' << r.summary.filter_changes << '\n';
  }
  // to sweep.csv.tmp (a new file), renamed into place
  write_file_replacing(path, out.str());
}

std::string sweep_report(const Scenario& s, const std::vector<SweepRow>& rows) {
  std::string out;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-6s %-10s %8s %5s %7s %5s %6s %s\n", "seed", "booths",
                "min_dist", "coll", "station", "road", "passed", "formed steps");
  out += buf;
  std::map<std::string, int> outcomes;
  int coll = 0, station = 0, road = 0, stalled = 0;
  for (const SweepRow& r : rows) {
    const EpisodeSummary& e = r.summary;
    std::string formed;
    for (std::size_t i = 0; i < e.vehicles.size(); ++i) {
      const auto& f = e.vehicles[i].opinion_formed_step;
      if (i) formed += ',';
      formed += f ? std::to_string(*f) : std::string("-");
    }
    std::snprintf(buf, sizeof buf, "%-6llu %-10s %8.2f %5s %7s %5s %6s %s\n",
                  static_cast<unsigned long long>(r.seed), assignment(e).c_str(), e.min_distance,
                  e.collision ? "YES" : "no", e.obstacle_entered ? "YES" : "no",
                  e.road_departure ? "YES" : "no", e.passed_all ? "yes" : "NO", formed.c_str());
    out += buf;
    ++outcomes[assignment(e)];
    coll += e.collision;
    station += e.obstacle_entered;
    road += e.road_departure;
    stalled += !e.passed_all;
  }
  const int n = static_cast<int>(rows.size());
  std::snprintf(buf, sizeof buf, "\n%s over %d seeds (%d steps each):\n", s.name.c_str(), n,
                rows.empty() ? 0 : rows[0].summary.steps);
  out += buf;
  for (const auto& [a, c] : outcomes) {
    std::snprintf(buf, sizeof buf, "  booths %-10s %3d / %d (%.0f%%)\n", a.c_str(), c, n,
                  100.0 * c / std::max(n, 1));
    out += buf;
  }
  std::snprintf(buf, sizeof buf,
                "  collisions %d, station entered %d, road departures %d, not past the station "
                "(stalled) %d\n",
                coll, station, road, stalled);
  return out + buf;
}

}  // namespace og
