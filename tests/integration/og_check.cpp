// og_check: the assertions the integration test scripts make on a run's
// files, with messages that say what differed.
//
//   og_check csv-equal A.csv B.csv [TOL]     same header, same rows, |a - b| <= TOL (1e-9)
//   og_check json FILE KEY OP VALUE          KEY like "collision" or "vehicles.1.booth";
//                                            OP one of == != < <= > >=; VALUE a number,
//                                            true, false or null
//   og_check csv-varies FILE COLUMN          COLUMN has finite values that change
//   og_check csv-rows FILE N                 FILE has exactly N data rows, steps 0..N-1 once each
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

using Rows = std::vector<std::vector<std::string>>;

Rows read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  Rows rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  if (rows.empty()) throw std::runtime_error(path + " is empty");
  return rows;
}

int csv_equal(const std::string& a, const std::string& b, double tol) {
  const Rows ra = read_csv(a), rb = read_csv(b);
  if (ra[0] != rb[0]) {
    std::fprintf(stderr, "headers differ\n");
    return 1;
  }
  if (ra.size() != rb.size()) {
    std::fprintf(stderr, "%s has %zu rows, %s %zu\n", a.c_str(), ra.size() - 1, b.c_str(),
                 rb.size() - 1);
    return 1;
  }
  double worst = 0.0;
  for (std::size_t r = 1; r < ra.size(); ++r) {
    for (std::size_t c = 0; c < ra[r].size(); ++c) {
      const double x = std::stod(ra[r][c]), y = std::stod(rb[r][c]);
      const double d = (std::isnan(x) && std::isnan(y)) ? 0.0 : std::abs(x - y);
      if (!(d <= tol)) {
        std::fprintf(stderr, "row %zu column %s: %s vs %s (|diff| %.3g > %.3g)\n", r - 1,
                     ra[0][c].c_str(), ra[r][c].c_str(), rb[r][c].c_str(), d, tol);
        return 1;
      }
      worst = std::max(worst, d);
    }
  }
  std::printf("csv-equal: %zu rows, largest difference %.3g (tolerance %.3g)\n", ra.size() - 1,
              worst, tol);
  return 0;
}

int json_check(const std::string& file, const std::string& key, const std::string& op,
               const std::string& value) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot read " + file);
  nlohmann::json j = nlohmann::json::parse(in);
  const nlohmann::json* cur = &j;
  std::stringstream ks(key);
  std::string part;
  while (std::getline(ks, part, '.')) {
    if (cur->is_array()) {
      cur = &cur->at(std::stoul(part));
    } else if (cur->contains(part)) {
      cur = &(*cur)[part];
    } else {
      std::fprintf(stderr, "%s: no key '%s'\n", file.c_str(), key.c_str());
      return 1;
    }
  }
  const nlohmann::json want = nlohmann::json::parse(value);
  bool ok = false;
  if (cur->is_number() && want.is_number()) {
    const double a = cur->get<double>(), b = want.get<double>();
    ok = op == "=="   ? a == b
         : op == "!=" ? a != b
         : op == "<"  ? a < b
         : op == "<=" ? a <= b
         : op == ">"  ? a > b
         : op == ">=" ? a >= b
                      : false;
  } else if (op == "==" || op == "!=") {
    ok = (*cur == want) == (op == "==");
  }
  if (!ok) {
    std::fprintf(stderr, "%s: %s is %s, expected %s %s\n", file.c_str(), key.c_str(),
                 cur->dump().c_str(), op.c_str(), value.c_str());
    return 1;
  }
  std::printf("json: %s = %s (%s %s)\n", key.c_str(), cur->dump().c_str(), op.c_str(),
              value.c_str());
  return 0;
}

int csv_varies(const std::string& file, const std::string& col) {
  const Rows r = read_csv(file);
  std::size_t c = 0;
  while (c < r[0].size() && r[0][c] != col) ++c;
  if (c == r[0].size()) {
    std::fprintf(stderr, "%s: no column '%s'\n", file.c_str(), col.c_str());
    return 1;
  }
  double lo = INFINITY, hi = -INFINITY;
  for (std::size_t i = 1; i < r.size(); ++i) {
    const double v = std::stod(r[i][c]);
    if (!std::isfinite(v)) {
      std::fprintf(stderr, "%s: %s is not finite in row %zu\n", file.c_str(), col.c_str(), i - 1);
      return 1;
    }
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(hi > lo)) {
    std::fprintf(stderr, "%s: %s never changes (%g)\n", file.c_str(), col.c_str(), lo);
    return 1;
  }
  std::printf("csv-varies: %s from %g to %g\n", col.c_str(), lo, hi);
  return 0;
}

int csv_rows(const std::string& file, long n) {
  const Rows r = read_csv(file);
  std::set<long> seen;
  for (std::size_t i = 1; i < r.size(); ++i) {
    const long step = std::stol(r[i][0]);
    if (!seen.insert(step).second) {
      std::fprintf(stderr, "%s: step %ld recorded twice\n", file.c_str(), step);
      return 1;
    }
  }
  if (static_cast<long>(seen.size()) != n ||
      (n > 0 && (*seen.begin() != 0 || *seen.rbegin() != n - 1))) {
    std::fprintf(stderr, "%s: %zu distinct steps, expected 0..%ld\n", file.c_str(), seen.size(),
                 n - 1);
    return 1;
  }
  std::printf("csv-rows: %ld steps, each once\n", n);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::vector<std::string> a(argv + 1, argv + argc);
    if (a.size() >= 3 && a[0] == "csv-equal") {
      return csv_equal(a[1], a[2], a.size() > 3 ? std::stod(a[3]) : 1e-9);
    }
    if (a.size() == 5 && a[0] == "json") return json_check(a[1], a[2], a[3], a[4]);
    if (a.size() == 3 && a[0] == "csv-varies") return csv_varies(a[1], a[2]);
    if (a.size() == 3 && a[0] == "csv-rows") return csv_rows(a[1], std::stol(a[2]));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "og_check: %s\n", e.what());
    return 2;
  }
  std::fprintf(stderr, "usage: see the header of tests/integration/og_check.cpp\n");
  return 2;
}
