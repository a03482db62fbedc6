// episode.png with gnuplot, laid out like the paper's Fig. 2-4:
//   top:    the road seen from above: road edges, booth lanes (dashed), the
//           station circles, every car's path and a snapshot of each car
//           about every 2 s;
//   below:  one row per agent: its opinion z over time, softmax(z) over time,
//           attention lambda (left axis) and PoI (right axis) over time.
// The data files and the script go to a new private directory next to the
// PNG (mkdtemp: made by this process, mode 0700, so nothing in it is a
// planted link), gnuplot draws into it, the PNG is renamed into place (over
// a regular file, never a symbolic link) and the directory is removed.
// Plotting never throws: failures return false with a reason.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "opinion/softmax.hpp"
#include "record/record.hpp"
#include "util/files.hpp"

#ifndef OG_GNUPLOT
#define OG_GNUPLOT "gnuplot"
#endif

namespace og {
namespace {

namespace fs = std::filesystem;

constexpr double kCarLength = 4.5;  // snapshot rectangle, m
constexpr double kCarWidth = 2.0;
constexpr double kSnapshotEvery = 2.0;  // s
constexpr int kCanvasWidth = 1600;
constexpr int kTopPanelPx = 400;   // height of the road panel
constexpr int kTitlePx = 40;       // multiplot title
constexpr int kAgentRowsPx = 560;  // shared by the agent rows (2 agents: 1000 px in all)
constexpr int kMinAgentRowPx = 220;

const char* const kCarColours[] = {"#1f77b4", "#d62728", "#2ca02c",
                                   "#e6a000", "#17becf", "#7f7f7f"};
const char* const kBoothColours[] = {"#ff7f0e", "#9467bd", "#8c564b",
                                     "#e377c2", "#bcbd22", "#2ca02c"};

// A gnuplot single-quoted string: no escapes except '' for a quote.
std::string gq(const std::string& s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'') out += "''";
    else out += c;
  }
  return out + "'";
}

// A POSIX shell single-quoted word.
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

bool find_executable(const std::string& name, std::string* found) {
  if (name.find('/') != std::string::npos) {
    if (::access(name.c_str(), X_OK) == 0) {
      if (found) *found = name;
      return true;
    }
    return false;
  }
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    const std::string candidate = (dir.empty() ? std::string(".") : dir) + "/" + name;
    if (::access(candidate.c_str(), X_OK) == 0) {
      if (found) *found = candidate;
      return true;
    }
  }
  return false;
}

// Removes the temporary directory however plot_episode leaves.
struct TempDir {
  fs::path path;
  ~TempDir() {
    if (!path.empty()) {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  }
};

// One vehicle's positions over the episode: every recorded step, then the
// final state; with the time of each.
struct Track {
  std::vector<double> t;
  std::vector<VehState> x;
};

std::vector<Track> tracks(const Scenario& s, const EpisodeRecord& r) {
  const int n = s.num_vehicles();
  std::vector<Track> out(n);
  for (const StepRecord& row : r.steps) {
    for (int i = 0; i < n && i < static_cast<int>(row.x.size()); ++i) {
      out[i].t.push_back(row.t);
      out[i].x.push_back(row.x[i]);
    }
  }
  if (static_cast<int>(r.final_state.size()) == n) {
    const double t_end = r.steps.empty() ? 0.0 : r.steps.back().t + s.dt;
    for (int i = 0; i < n; ++i) {
      out[i].t.push_back(t_end);
      out[i].x.push_back(r.final_state[i]);
    }
  }
  return out;
}

// Writes the data files and returns the gnuplot script.
std::string build_script(const fs::path& dir, const fs::path& png, const Scenario& s,
                         const EpisodeRecord& r) {
  const int n = s.num_vehicles();
  const Geometry& g = s.geometry;
  const std::vector<Track> tr = tracks(s, r);

  // --- data files -----------------------------------------------------------
  const fs::path circles = dir / "circles.dat";
  {
    std::ofstream f(circles);
    const std::vector<Circle> station = g.all_circles();
    for (const Circle& c : station) {
      for (int k = 0; k <= 72; ++k) {
        const double a = 2.0 * std::numbers::pi * k / 72.0;
        f << num(c.cx + c.radius * std::cos(a)) << ' ' << num(c.cy + c.radius * std::sin(a))
          << '\n';
      }
      f << '\n';  // a blank line ends one polygon
    }
    if (station.empty()) f << "NaN NaN\n";
  }
  // where a safety filter replaced a car's planned control
  const fs::path filtered = dir / "filtered.dat";
  int filtered_points = 0;
  {
    std::ofstream f(filtered);
    for (const StepRecord& row : r.steps) {
      for (std::size_t i = 0; i < row.safety.size() && i < row.x.size(); ++i) {
        if (row.safety[i] <= 0) continue;
        f << num(row.x[i](PX)) << ' ' << num(row.x[i](PY)) << '\n';
        ++filtered_points;
      }
    }
    if (filtered_points == 0) f << "NaN NaN\n";
  }
  const int stride = std::max(1, static_cast<int>(std::lround(kSnapshotEvery / s.dt)));
  std::vector<fs::path> traj_files, snap_files, agent_files;
  for (int i = 0; i < n; ++i) {
    traj_files.push_back(dir / ("traj" + std::to_string(i + 1) + ".dat"));
    snap_files.push_back(dir / ("snap" + std::to_string(i + 1) + ".dat"));
    std::ofstream f(traj_files.back());
    for (std::size_t k = 0; k < tr[i].x.size(); ++k) {
      f << num(tr[i].t[k]) << ' ' << num(tr[i].x[k](PX)) << ' ' << num(tr[i].x[k](PY)) << '\n';
    }
    // snapshots: oriented rectangles, each a closed polygon
    std::ofstream sf(snap_files.back());
    for (std::size_t k = 0; k < tr[i].x.size(); ++k) {
      const bool last = k + 1 == tr[i].x.size();
      if (k % stride != 0 && !last) continue;
      const VehState& x = tr[i].x[k];
      const double c = std::cos(x(PHI)), sn = std::sin(x(PHI));
      const double hl = kCarLength / 2, hw = kCarWidth / 2;
      const double corners[5][2] = {{hl, hw}, {-hl, hw}, {-hl, -hw}, {hl, -hw}, {hl, hw}};
      for (const auto& p : corners) {
        sf << num(x(PX) + c * p[0] - sn * p[1]) << ' ' << num(x(PY) + sn * p[0] + c * p[1]) << '\n';
      }
      sf << '\n';
    }
    if (tr[i].x.empty()) {
      f << "NaN NaN NaN\n";
      sf << "NaN NaN\n";
    }
  }
  for (int i = 0; i < n; ++i) {
    agent_files.push_back(dir / ("agent" + std::to_string(i + 1) + ".dat"));
    std::ofstream f(agent_files.back());
    const int m = static_cast<int>(s.vehicles[i].options.size());
    bool any = false;
    for (const StepRecord& row : r.steps) {
      if (static_cast<int>(row.z.size()) <= i || row.z[i].size() != m) continue;
      any = true;
      const Eigen::VectorXd p = softmax(row.z[i]);
      f << num(row.t);
      for (int j = 0; j < m; ++j) f << ' ' << num(row.z[i](j));
      for (int j = 0; j < m; ++j) f << ' ' << num(p(j));
      f << ' ' << num(i < static_cast<int>(row.lambda.size()) ? row.lambda[i] : NAN);
      f << ' ' << num(i < static_cast<int>(row.poi.size()) ? row.poi[i] : NAN) << '\n';
    }
    if (!any) {
      f << "NaN";
      for (int j = 0; j < 2 * m + 2; ++j) f << " NaN";
      f << '\n';
    }
  }

  // --- ranges and annotations -----------------------------------------------
  double xmin = 0.0, xmax = 100.0;
  double ymin = g.road_y_min - 1.5, ymax = g.road_y_max + 1.5;
  double t_end = s.dt;
  for (const Track& t : tr) {
    for (std::size_t k = 0; k < t.x.size(); ++k) {
      xmin = std::min(xmin, t.x[k](PX) - 5.0);
      xmax = std::max(xmax, t.x[k](PX) + 5.0);
      ymin = std::min(ymin, t.x[k](PY) - 1.5);
      ymax = std::max(ymax, t.x[k](PY) + 1.5);
      t_end = std::max(t_end, t.t[k]);
    }
  }
  std::optional<EpisodeSummary> sum;
  try {
    sum = summarize(s, r);
  } catch (const std::exception&) {
    // an inconsistent record still gets a figure, just without the outcome
  }
  std::string title = s.name + ":";
  for (int i = 0; i < n; ++i) {
    title += (i ? ",  " : "  ") + std::string("car ") + std::to_string(i + 1) + " (" +
             to_string(s.vehicles[i].policy) + ") -> ";
    title += sum && sum->vehicles[i].booth ? "booth " + std::to_string(*sum->vehicles[i].booth)
                                           : std::string("no booth");
  }
  if (sum && n >= 2) {
    title += "   |   min distance " + num(std::round(sum->min_distance * 100) / 100) + " m";
    if (sum->collision) title += " (COLLISION)";
  }
  if (sum && sum->obstacle_entered) title += "   |   OBSTACLE ENTERED";
  if (r.partial) title += "   |   PARTIAL";

  // time at which each car's lane cost switches on (px >= px_lb)
  std::vector<std::optional<double>> lane_on(n);
  for (int i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < tr[i].x.size(); ++k) {
      if (tr[i].x[k](PX) >= s.costs.px_lb) {
        lane_on[i] = tr[i].t[k];
        break;
      }
    }
  }

  // --- script ---------------------------------------------------------------
  const int row_px = std::max(kMinAgentRowPx, n > 0 ? kAgentRowsPx / n : kAgentRowsPx);
  const int height = kTitlePx + kTopPanelPx + row_px * std::max(n, 1);
  const double H = height;
  std::ostringstream o;
  o << "# generated by og::plot_episode\n"
    << "set encoding utf8\n"
    << "set terminal pngcairo size " << kCanvasWidth << "," << height
    << " font 'Sans,10' noenhanced\n"
    << "set output " << gq(png.string()) << "\n"
    << "set datafile missing 'NaN'\n"
    << "set lmargin 10\nset rmargin 10\n"
    << "set multiplot title " << gq(title) << " font 'Sans,13'\n";

  // Top panel: the road.
  o << "set origin 0," << num((H - kTitlePx - kTopPanelPx) / H) << "\n"
    << "set size 1," << num(kTopPanelPx / H) << "\n"
    << "set xrange [" << num(xmin) << ":" << num(xmax) << "]\n"
    << "set yrange [" << num(ymin) << ":" << num(ymax) << "]\n"
    << "set xlabel 'x [m]'\nset ylabel 'y [m]'\n"
    << "set grid front lc rgb '#e0e0e0'\n"
    << "set key outside top center horizontal samplen 2\n";
  for (std::size_t b = 0; b < g.booth_y.size(); ++b) {
    o << "set label " << b + 1 << " " << gq("booth " + std::to_string(b + 1)) << " at "
      << num(xmax - 1.0) << "," << num(g.booth_y[b] + 0.45) << " right tc rgb '"
      << booth_colour(static_cast<int>(b)) << "'\n";
  }
  o << "set arrow 1 from " << num(s.costs.px_lb) << "," << num(ymin) << " to " << num(s.costs.px_lb)
    << "," << num(ymax) << " nohead dt 3 lc rgb '#808080'\n"
    << "set label 50 'px_lb' at " << num(s.costs.px_lb + 0.5) << "," << num(ymin + 0.4)
    << " tc rgb '#808080'\n";
  o << "plot " << gq(circles.string())
    << " with filledcurves closed fc rgb '#c8c8c8' fs solid 1.0 title 'toll station', \\\n"
    << "  " << gq(circles.string()) << " with lines lc rgb '#707070' lw 1 notitle, \\\n"
    << "  " << num(g.road_y_min) << " with lines lc rgb 'black' lw 2.5 title 'road edge', \\\n"
    << "  " << num(g.road_y_max) << " with lines lc rgb 'black' lw 2.5 notitle";
  for (std::size_t b = 0; b < g.booth_y.size(); ++b) {
    o << ", \\\n  " << num(g.booth_y[b]) << " with lines dt 2 lw 1.5 lc rgb '"
      << booth_colour(static_cast<int>(b)) << "' " << (b == 0 ? "title 'booth lanes'" : "notitle");
  }
  for (int i = 0; i < n; ++i) {
    std::string car = "car " + std::to_string(i + 1) + " (" + to_string(s.vehicles[i].policy) + ")";
    o << ", \\\n  " << gq(snap_files[i].string()) << " with filledcurves closed fc rgb '"
      << car_colour(i) << "' fs transparent solid 0.35 noborder notitle"
      << ", \\\n  " << gq(snap_files[i].string()) << " with lines lw 1 lc rgb '" << car_colour(i)
      << "' notitle"
      << ", \\\n  " << gq(traj_files[i].string()) << " using 2:3 with lines lw 2.5 lc rgb '"
      << car_colour(i) << "' title " << gq(car);
  }
  if (filtered_points > 0) {
    o << ", \\\n  " << gq(filtered.string())
      << " using 1:2 with points pt 2 ps 0.6 lc rgb 'black' title "
      << gq("safety filter changed the plan (" + std::to_string(filtered_points) + " car-steps)");
  }
  o << "\n";
  // Agent panels: the opinion curves take their booth's colour (the booth
  // labels of the road panel are the legend); the few other entries go in
  // one line above each panel, clear of the curves.
  o << "unset label\nunset arrow\nunset grid\n"
    << "set key outside top center horizontal samplen 1.5 font ',9'\n"
    << "set tmargin 3.5\nset bmargin 3\n";  // fixed, so all panels align

  // Agent rows.
  const double col_w = 1.0 / 3.0;
  for (int i = 0; i < n; ++i) {
    const int m = static_cast<int>(s.vehicles[i].options.size());
    const fs::path& file = agent_files[i];
    const double y0 = (H - kTitlePx - kTopPanelPx - (i + 1) * row_px) / H;
    const std::string who =
        "car " + std::to_string(i + 1) + " (" + to_string(s.vehicles[i].policy) + ")";
    const bool bottom = i == n - 1;
    o << "set xrange [0:" << num(t_end) << "]\n"
      << (bottom ? "set xlabel 't [s]'\n" : "unset xlabel\n");
    // lane cost switching on for this car: dotted vertical line
    std::string lane_line;
    if (lane_on[i]) {
      o << "set arrow 1 from " << num(*lane_on[i]) << ", graph 0 to " << num(*lane_on[i])
        << ", graph 1 nohead dt 3 lc rgb '#808080'\n";
      lane_line = ", \\\n  NaN with lines dt 3 lc rgb '#808080' title 'px >= px_lb'";
    } else {
      o << "unset arrow 1\n";
    }

    // opinions z
    o << "set origin 0," << num(y0) << "\nset size " << num(col_w) << "," << num(row_px / H) << "\n"
      << "set title " << gq(who + ": opinion z   (line colour = booth, as in the road panel)")
      << "\n"
      << "set autoscale y\nset ylabel 'z'\n"
      << "plot ";
    for (int j = 0; j < m; ++j) {
      const int b = s.vehicles[i].options[j].booth;
      o << (j ? ", \\\n  " : "") << gq(file.string()) << " using 1:" << 2 + j
        << " with lines lw 2 lc rgb '" << booth_colour(b) << "' notitle";
    }
    o << lane_line << "\n";

    // softmax(z)
    o << "set origin " << num(col_w) << "," << num(y0) << "\n"
      << "set title " << gq(who + ": softmax(z)   (solid vertical: opinion formed)") << "\n"
      << "set yrange [-0.02:1.02]\nset ylabel 'probability'\n";
    if (sum && sum->vehicles[i].opinion_formed_step) {
      // mark the step the opinion formed
      double t_formed = 0.0;
      for (const StepRecord& row : r.steps) {
        if (row.step == *sum->vehicles[i].opinion_formed_step) t_formed = row.t;
      }
      o << "set arrow 2 from " << num(t_formed) << ", graph 0 to " << num(t_formed)
        << ", graph 1 nohead lw 1.5 lc rgb 'black'\n";
    }
    o << "plot ";
    for (int j = 0; j < m; ++j) {
      const int b = s.vehicles[i].options[j].booth;
      o << (j ? ", \\\n  " : "") << gq(file.string()) << " using 1:" << 2 + m + j
        << " with lines lw 2 lc rgb '" << booth_colour(b) << "' notitle";
    }
    o << ", \\\n  " << num(s.ginod.formed_threshold)
      << " with lines dt 2 lc rgb '#606060' title 'threshold'";
    o << "\nunset arrow 2\n";

    // attention and PoI
    o << "set origin " << num(2 * col_w) << "," << num(y0) << "\n"
      << "set title " << gq(who + ": attention and price of indecision") << "\n"
      << "set autoscale y\nset ylabel 'attention lambda'\n"
      << "set y2tics\nset ytics nomirror\nset y2label 'PoI'\n"
      << "plot " << gq(file.string()) << " using 1:" << 2 + 2 * m
      << " axes x1y1 with lines lw 2 lc rgb '#000000' title 'lambda', \\\n  " << gq(file.string())
      << " using 1:" << 3 + 2 * m
      << " axes x1y2 with lines lw 1.5 dt 4 lc rgb '#d62728' title 'PoI (right axis)'\n"
      << "unset y2tics\nunset y2label\nset ytics mirror\n";
  }
  o << "unset multiplot\nset output\n";
  return o.str();
}

bool fail(std::string* error, const std::string& msg) {
  if (error) *error = msg;
  else std::fprintf(stderr, "plot_episode: %s\n", msg.c_str());
  return false;
}

}  // namespace

const char* car_colour(int i) { return kCarColours[i % std::size(kCarColours)]; }
const char* booth_colour(int b) { return kBoothColours[b % std::size(kBoothColours)]; }

bool gnuplot_available() { return find_executable(OG_GNUPLOT, nullptr); }

bool plot_episode(const std::string& png_path, const Scenario& s, const EpisodeRecord& r,
                  std::string* error) {
  try {
    const fs::path png = fs::absolute(png_path);
    try {
      refuse_symlink(png.string());  // renamed over below: never a link of that name
    } catch (const FileError& e) {
      return fail(error, e.what());
    }
    std::string gnuplot;
    if (!find_executable(OG_GNUPLOT, &gnuplot)) {
      return fail(error, std::string("gnuplot not found (OG_GNUPLOT = '") + OG_GNUPLOT + "')");
    }
    if (r.steps.empty()) return fail(error, "the episode record has no steps");

    const fs::path parent = png.parent_path();
    std::string templ = (parent / ("." + png.filename().string() + ".plot-XXXXXX")).string();
    if (::mkdtemp(templ.data()) == nullptr) {
      return fail(error, "cannot create a temporary directory next to '" + png_path + "'");
    }
    TempDir tmp{fs::path(templ)};

    const fs::path out_png = tmp.path / "episode.png";
    const fs::path script = tmp.path / "episode.gp";
    {
      std::ofstream f(script);
      f << build_script(tmp.path, out_png, s, r);
      f.flush();
      if (!f) return fail(error, "cannot write the gnuplot script in '" + tmp.path.string() + "'");
    }

    const std::string cmd = shell_quote(gnuplot) + " " + shell_quote(script.string()) + " 2>&1";
    FILE* pipe = ::popen(cmd.c_str(), "r");
    if (!pipe) return fail(error, "cannot run '" + gnuplot + "'");
    std::string output;
    char buf[512];
    while (std::fgets(buf, sizeof buf, pipe)) {
      if (output.size() < 4000) output += buf;
    }
    const int status = ::pclose(pipe);
    if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::string why = status != -1 && WIFEXITED(status)
                            ? "exit status " + std::to_string(WEXITSTATUS(status))
                            : std::string("abnormal termination");
      return fail(error, "gnuplot failed (" + why + "): " + output);
    }
    std::error_code ec;
    const auto size = fs::file_size(out_png, ec);
    if (ec || size == 0) return fail(error, "gnuplot produced no image: " + output);
    fs::rename(out_png, png, ec);
    if (ec) {
      return fail(error, "cannot move the image to '" + png_path + "': " + ec.message());
    }
    return true;
  } catch (const std::exception& e) {
    return fail(error, std::string("plotting failed: ") + e.what());
  } catch (...) {
    return fail(error, "plotting failed");
  }
}

}  // namespace og
