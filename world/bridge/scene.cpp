#include "world/bridge/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "opinion/softmax.hpp"
#include "record/record.hpp"

namespace og::bridge {

using nlohmann::json;

namespace {

constexpr double kCarLength = 4.0, kCarWidth = 1.8, kCarHeight = 1.4;
constexpr double kDash = 2.0;  // booth lanes: dashes of 2 m every 4 m

json color(const char* hex, double a = 1.0) {
  unsigned r = 0, g = 0, b = 0;
  std::sscanf(hex, "#%02x%02x%02x", &r, &g, &b);
  return {{"r", r / 255.0}, {"g", g / 255.0}, {"b", b / 255.0}, {"a", a}};
}
json color(double r, double g, double b, double a = 1.0) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}
json vec3(double x, double y, double z) { return {{"x", x}, {"y", y}, {"z", z}}; }
json pose(double x, double y, double z, double yaw = 0.0) {
  return {{"position", vec3(x, y, z)},
          {"orientation",
           {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(yaw / 2)}, {"w", std::cos(yaw / 2)}}}};
}
json stamp(double t) {
  const std::uint64_t ns = time_ns(t);
  return {{"sec", ns / 1000000000ULL}, {"nsec", ns % 1000000000ULL}};
}
json entity(const std::string& id, double t) {
  return {{"timestamp", stamp(t)},
          {"frame_id", "world"},
          {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}},
          {"frame_locked", false},
          {"metadata", json::array()},
          {"arrows", json::array()},
          {"cubes", json::array()},
          {"spheres", json::array()},
          {"cylinders", json::array()},
          {"lines", json::array()},
          {"triangles", json::array()},
          {"texts", json::array()},
          {"models", json::array()}};
}
json line(int type, const json& points, const json& c, double thickness) {
  return {{"type", type},
          {"pose", pose(0, 0, 0)},
          {"thickness", thickness},
          {"scale_invariant", false},
          {"points", points},
          {"color", c},
          {"colors", json::array()},
          {"indices", json::array()}};
}
json text(double x, double y, double z, const std::string& s, const json& c, double size) {
  return {{"pose", pose(x, y, z)},   {"billboard", true}, {"font_size", size},
          {"scale_invariant", true}, {"color", c},        {"text", s}};
}
bool known(const Frame& f, int i) {
  return i < static_cast<int>(f.z.size()) && f.z[i].size() > 0 && f.z[i].allFinite();
}
double at(const std::vector<double>& v, int i) {
  return i < static_cast<int>(v.size()) ? v[i] : std::nan("");
}
json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
std::string fixed(double v, int digits) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

}  // namespace

std::uint64_t time_ns(double t) {
  if (!(t > 0.0)) return 0;
  return static_cast<std::uint64_t>(std::llround(t * 1e9));
}

RoadExtent road_extent(const Scenario& s) {
  double x0 = 0.0;
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    x0 = i == 0 ? s.vehicles[i].x0(0) : std::min(x0, s.vehicles[i].x0(0));
  }
  const Geometry& g = s.geometry;
  return {std::floor(x0 - 10.0), std::ceil(std::max(g.pass_x, g.station_x_max) + 25.0)};
}

std::string scene_json(const Scenario& s, const Frame& f) {
  const Geometry& g = s.geometry;
  const RoadExtent ext = road_extent(s);
  json road = entity("road", f.t);
  for (double y : {g.road_y_min, g.road_y_max}) {
    road["lines"].push_back(
        line(0, {vec3(ext.x_min, y, 0), vec3(ext.x_max, y, 0)}, color(0.1, 0.1, 0.1), 0.15));
  }
  for (std::size_t b = 0; b < g.booth_y.size(); ++b) {
    json pts = json::array();
    for (double x = ext.x_min; x + kDash <= ext.x_max; x += 2 * kDash) {
      pts.push_back(vec3(x, g.booth_y[b], 0));
      pts.push_back(vec3(x + kDash, g.booth_y[b], 0));
    }
    road["lines"].push_back(line(2, pts, color(booth_colour(static_cast<int>(b))), 0.1));
    road["texts"].push_back(text(ext.x_max - 2.0, g.booth_y[b] + 0.6, 0.2,
                                 "booth " + std::to_string(b + 1),
                                 color(booth_colour(static_cast<int>(b))), 14));
  }
  for (const Circle& c : g.all_circles()) {
    json cyl = {{"pose", pose(c.cx, c.cy, 0.25)},
                {"size", vec3(2 * c.radius, 2 * c.radius, 0.5)},
                {"bottom_scale", 1.0},
                {"top_scale", 1.0},
                {"color", color(0.55, 0.55, 0.55, 0.8)}};
    road["cylinders"].push_back(cyl);
  }
  json entities = json::array({road});
  for (int i = 0; i < s.num_vehicles() && i < static_cast<int>(f.x.size()); ++i) {
    const VehState& x = f.x[i];
    json car = entity("car" + std::to_string(i + 1), f.t);
    std::string label = s.vehicles[i].name;
    json c = color(0.5, 0.5, 0.5);
    if (known(f, i)) {
      const Eigen::VectorXd p = softmax(f.z[i]);
      const int best = argmax_lowest(p);
      const int booth = s.vehicles[i].options[best].booth;
      c = color(booth_colour(booth));
      label += "  booth " + std::to_string(booth + 1) + " " + fixed(p(best), 2);
    }
    car["cubes"].push_back({{"pose", pose(x(0), x(1), kCarHeight / 2, x(2))},
                            {"size", vec3(kCarLength, kCarWidth, kCarHeight)},
                            {"color", c}});
    car["texts"].push_back(text(x(0), x(1), kCarHeight + 0.8, label, color(0, 0, 0), 14));
    car["metadata"].push_back({{"key", "step"}, {"value", std::to_string(f.step)}});
    car["metadata"].push_back({{"key", "speed"}, {"value", fixed(x(3), 3)}});
    entities.push_back(car);
  }
  return json{{"deletions", json::array()}, {"entities", entities}}.dump();
}

std::string opinion_json(const Scenario& s, const Frame& f, int i) {
  if (!known(f, i)) return "";
  const Eigen::VectorXd p = softmax(f.z[i]);
  const int best = argmax_lowest(p);
  std::vector<int> option_booths;
  for (const OptionSpec& o : s.vehicles[i].options) option_booths.push_back(o.booth + 1);
  json j = {{"vehicle", i + 1},
            {"name", s.vehicles[i].name},
            {"step", f.step},
            {"t", f.t},
            {"z", std::vector<double>(f.z[i].data(), f.z[i].data() + f.z[i].size())},
            {"p", std::vector<double>(p.data(), p.data() + p.size())},
            {"booth", s.vehicles[i].options[best].booth + 1},
            {"option_booths", option_booths},
            {"attention", number_or_null(at(f.attention, i))},
            {"poi", number_or_null(at(f.poi, i))},
            {"formed", p(best) > s.ginod.formed_threshold}};
  return j.dump();
}

std::string episode_json(const Frame& f) {
  return json{{"source", f.source},
              {"world_id", f.world_id},
              {"episode_id", std::to_string(f.episode_id)},
              {"status", f.status},
              {"status_reason", f.status_reason},
              {"step", f.step},
              {"t", f.t},
              {"lockstep", f.lockstep},
              {"deadline_misses", f.counters.deadline_misses},
              {"fallbacks", f.counters.fallbacks},
              {"rejected_samples", f.counters.rejected_samples}}
      .dump();
}

std::string world_state_json(const Scenario& s, const Frame& f) {
  json v = json::array();
  for (int i = 0; i < static_cast<int>(f.x.size()); ++i) {
    json e = {
        {"vehicle", i + 1},
        {"name", i < s.num_vehicles() ? s.vehicles[i].name : ""},
        {"px", f.x[i](0)},
        {"py", f.x[i](1)},
        {"phi", f.x[i](2)},
        {"v", f.x[i](3)},
        {"agent", i < static_cast<int>(f.agent.size()) ? f.agent[i] : ""},
        {"attention", number_or_null(at(f.attention, i))},
        {"z", known(f, i) ? json(std::vector<double>(f.z[i].data(), f.z[i].data() + f.z[i].size()))
                          : json::array()}};
    v.push_back(e);
  }
  return json{{"world_id", f.world_id}, {"episode_id", std::to_string(f.episode_id)},
              {"step", f.step},         {"sim_time", f.t},
              {"status", f.status},     {"lockstep", f.lockstep},
              {"vehicles", v}}
      .dump();
}

// ---------------------------------------------------------------------------
// Schemas (JSON Schema, draft 7 keywords only)

namespace {

json num() { return {{"type", "number"}}; }
json integer(int min = 0) { return {{"type", "integer"}, {"minimum", min}}; }
json str() { return {{"type", "string"}}; }
json boolean() { return {{"type", "boolean"}}; }
json array_of(const json& items) { return {{"type", "array"}, {"items", items}}; }
json object(const std::string& title, const std::vector<std::pair<std::string, json>>& props) {
  json p = json::object();
  json req = json::array();
  for (const auto& [k, v] : props) {
    p[k] = v;
    req.push_back(k);
  }
  return {{"title", title}, {"type", "object"}, {"properties", p}, {"required", req}};
}
json nullable_number() { return {{"type", json::array({"number", "null"})}}; }

}  // namespace

std::string scene_schema() {
  const json time = object("time", {{"sec", integer()}, {"nsec", integer()}});
  const json v3 = object("foxglove.Vector3", {{"x", num()}, {"y", num()}, {"z", num()}});
  const json q =
      object("foxglove.Quaternion", {{"x", num()}, {"y", num()}, {"z", num()}, {"w", num()}});
  const json ps = object("foxglove.Pose", {{"position", v3}, {"orientation", q}});
  const json col =
      object("foxglove.Color", {{"r", num()}, {"g", num()}, {"b", num()}, {"a", num()}});
  const json pt = object("foxglove.Point3", {{"x", num()}, {"y", num()}, {"z", num()}});
  const json cube = object("foxglove.CubePrimitive", {{"pose", ps}, {"size", v3}, {"color", col}});
  const json cyl = object(
      "foxglove.CylinderPrimitive",
      {{"pose", ps}, {"size", v3}, {"bottom_scale", num()}, {"top_scale", num()}, {"color", col}});
  const json ln =
      object("foxglove.LinePrimitive", {{"type", {{"type", "integer"}, {"enum", {0, 1, 2}}}},
                                        {"pose", ps},
                                        {"thickness", num()},
                                        {"scale_invariant", boolean()},
                                        {"points", array_of(pt)},
                                        {"color", col},
                                        {"colors", array_of(col)},
                                        {"indices", array_of(integer())}});
  const json tx = object("foxglove.TextPrimitive", {{"pose", ps},
                                                    {"billboard", boolean()},
                                                    {"font_size", num()},
                                                    {"scale_invariant", boolean()},
                                                    {"color", col},
                                                    {"text", str()}});
  const json kv = object("foxglove.KeyValuePair", {{"key", str()}, {"value", str()}});
  const json any = {{"type", "object"}};
  const json ent = object("foxglove.SceneEntity", {{"timestamp", time},
                                                   {"frame_id", str()},
                                                   {"id", str()},
                                                   {"lifetime", time},
                                                   {"frame_locked", boolean()},
                                                   {"metadata", array_of(kv)},
                                                   {"arrows", array_of(any)},
                                                   {"cubes", array_of(cube)},
                                                   {"spheres", array_of(any)},
                                                   {"cylinders", array_of(cyl)},
                                                   {"lines", array_of(ln)},
                                                   {"triangles", array_of(any)},
                                                   {"texts", array_of(tx)},
                                                   {"models", array_of(any)}});
  const json del = object("foxglove.SceneEntityDeletion",
                          {{"timestamp", time}, {"type", integer()}, {"id", str()}});
  return object("foxglove.SceneUpdate", {{"deletions", array_of(del)}, {"entities", array_of(ent)}})
      .dump();
}

std::string opinion_schema() {
  return object("og.Opinion", {{"vehicle", integer(1)},
                               {"name", str()},
                               {"step", integer()},
                               {"t", num()},
                               {"z", array_of(num())},
                               {"p", array_of(num())},
                               {"booth", integer(1)},
                               {"option_booths", array_of(integer(1))},
                               {"attention", nullable_number()},
                               {"poi", nullable_number()},
                               {"formed", boolean()}})
      .dump();
}

std::string episode_schema() {
  return object("og.Episode", {{"source", str()},
                               {"world_id", str()},
                               {"episode_id", str()},
                               {"status", str()},
                               {"status_reason", str()},
                               {"step", integer()},
                               {"t", num()},
                               {"lockstep", boolean()},
                               {"deadline_misses", integer()},
                               {"fallbacks", integer()},
                               {"rejected_samples", integer()}})
      .dump();
}

std::string world_state_schema() {
  const json veh = object("og.VehicleState", {{"vehicle", integer(1)},
                                              {"name", str()},
                                              {"px", num()},
                                              {"py", num()},
                                              {"phi", num()},
                                              {"v", num()},
                                              {"agent", str()},
                                              {"attention", nullable_number()},
                                              {"z", array_of(num())}});
  return object("og.WorldState", {{"world_id", str()},
                                  {"episode_id", str()},
                                  {"step", integer()},
                                  {"sim_time", num()},
                                  {"status", str()},
                                  {"lockstep", boolean()},
                                  {"vehicles", array_of(veh)}})
      .dump();
}

}  // namespace og::bridge
