#include "vcmp/io/constraints.hpp"

#include <cmath>
#include <fstream>
#include <set>

namespace vcmp {

using json = nlohmann::json;

namespace {

struct Ctx {
  std::string where;
  std::string at(const std::string& field) const { return where + ": " + field; }
};

void check_keys(const json& j, const std::set<std::string>& allowed, const std::string& where) {
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!allowed.count(it.key())) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw Error(where + ": unknown key '" + it.key() + "' (allowed: " + list + ")");
    }
}

double number(const json& j, const std::string& where) {
  if (!j.is_number()) throw Error(where + " must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw Error(where + " is not finite");
  return v;
}

std::vector<double> numbers(const json& j, std::size_t n, const std::string& where) {
  if (!j.is_array() || j.size() != n) throw Error(where + " must be an array of " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(number(j[i], where + "[" + std::to_string(i) + "]"));
  return out;
}

std::array<double, 6> bounds6(const json& j, const std::string& where) {
  // Bounds may use +-1e9 style large numbers for free rows; "inf" strings are not accepted.
  const auto v = numbers(j, 6, where);
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}

Transformd pose(const json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + " must be an object with position and orientation_wxyz");
  check_keys(j, {"position", "orientation_wxyz"}, where);
  Vec3d p{0, 0, 0};
  std::array<double, 4> q{1, 0, 0, 0};
  if (j.contains("position")) {
    const auto v = numbers(j["position"], 3, where + ".position");
    p = {v[0], v[1], v[2]};
  }
  if (j.contains("orientation_wxyz")) {
    const auto v = numbers(j["orientation_wxyz"], 4, where + ".orientation_wxyz");
    const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
    if (std::abs(n - 1) > 1e-3)
      throw Error(where + ".orientation_wxyz is not a unit quaternion (norm " + std::to_string(n) + "; allowed 1 +- 0.001)");
    q = {v[0] / n, v[1] / n, v[2] / n, v[3] / n};
  }
  return from_quaternion_xyz(q, p);
}

std::string text(const json& j, const std::string& key, const std::string& where) {
  if (!j.contains(key)) throw Error(where + ": missing '" + key + "'");
  if (!j[key].is_string()) throw Error(where + ": '" + key + "' must be a string");
  return j[key].get<std::string>();
}

void add_one(ConstraintSet& set, const json& c, std::size_t index, const std::string& file) {
  std::string name = "constraint_" + std::to_string(index);
  if (c.is_object() && c.contains("name") && c["name"].is_string()) name = c["name"].get<std::string>();
  const std::string where = file + ": constraints[" + std::to_string(index) + "] ('" + name + "')";
  if (!c.is_object()) throw Error(where + " must be an object");
  const std::string type = text(c, "type", where);
  auto field = [&](const std::string& f) { return where + "." + f; };
  if (type == "task_space" || type == "fixed_pose") {
    const bool fixed = type == "fixed_pose";
    if (fixed)
      check_keys(c, {"type", "name", "frame", "offset", "pose"}, where);
    else
      check_keys(c, {"type", "name", "frame", "offset", "reference", "lower", "upper"}, where);
    const std::string frame = text(c, "frame", where);
    const Transformd rTe = c.contains("offset") ? pose(c["offset"], field("offset")) : Transformd::identity();
    if (fixed) {
      if (!c.contains("pose")) throw Error(where + ": missing 'pose'");
      set.add_fixed_pose(name, frame, rTe, pose(c["pose"], field("pose")));
    } else {
      const Transformd wTr = c.contains("reference") ? pose(c["reference"], field("reference")) : Transformd::identity();
      if (!c.contains("lower") || !c.contains("upper")) throw Error(where + ": missing 'lower' or 'upper'");
      set.add_task_space(name, frame, rTe, wTr, bounds6(c["lower"], field("lower")), bounds6(c["upper"], field("upper")));
    }
  } else if (type == "relative_pose") {
    check_keys(c, {"type", "name", "frame", "relative_to", "target", "lower", "upper"}, where);
    const Transformd T = c.contains("target") ? pose(c["target"], field("target")) : Transformd::identity();
    std::array<double, 6> lo{0, 0, 0, 0, 0, 0}, hi = lo;
    if (c.contains("lower")) lo = bounds6(c["lower"], field("lower"));
    if (c.contains("upper")) hi = bounds6(c["upper"], field("upper"));
    set.add_relative_pose(name, text(c, "frame", where), text(c, "relative_to", where), T, lo, hi);
  } else if (type == "com_polygon") {
    check_keys(c, {"type", "name", "polygon"}, where);
    if (!c.contains("polygon") || !c["polygon"].is_array()) throw Error(where + ": 'polygon' must be an array of [x, y] points");
    std::vector<std::array<double, 2>> poly;
    for (std::size_t i = 0; i < c["polygon"].size(); ++i) {
      const auto v = numbers(c["polygon"][i], 2, field("polygon[" + std::to_string(i) + "]"));
      poly.push_back({v[0], v[1]});
    }
    set.add_com_polygon(name, std::move(poly));
  } else if (type == "distance") {
    check_keys(c, {"type", "name", "frame_a", "point_a", "frame_b", "point_b", "length", "min_length", "max_length"}, where);
    auto point = [&](const char* key) {
      if (!c.contains(key)) return Vec3d{0, 0, 0};
      const auto v = numbers(c[key], 3, field(key));
      return Vec3d{v[0], v[1], v[2]};
    };
    double lo = 0, hi = 0;
    if (c.contains("length")) {
      if (c.contains("min_length") || c.contains("max_length")) throw Error(where + ": give either 'length' or 'min_length'/'max_length'");
      lo = hi = number(c["length"], field("length"));
    } else {
      if (!c.contains("min_length") || !c.contains("max_length")) throw Error(where + ": missing 'length'");
      lo = number(c["min_length"], field("min_length"));
      hi = number(c["max_length"], field("max_length"));
    }
    set.add_distance(name, text(c, "frame_a", where), point("point_a"), text(c, "frame_b", where), point("point_b"), lo, hi);
  } else {
    throw Error(where + ": unknown type '" + type + "' (task_space, fixed_pose, relative_pose, com_polygon, distance)");
  }
}

}  // namespace

ConstraintSet constraints_from_json(const json& j, std::shared_ptr<const Model> model, const std::string& where) {
  const json* list = &j;
  if (j.is_object()) {
    check_keys(j, {"constraints", "settings", "robot", "description"}, where);
    if (!j.contains("constraints")) throw Error(where + ": missing 'constraints'");
    list = &j["constraints"];
  }
  if (!list->is_array()) throw Error(where + ": 'constraints' must be an array");
  if (list->empty()) throw Error(where + ": the constraint stack is empty");
  ConstraintSet set(std::move(model));
  for (std::size_t i = 0; i < list->size(); ++i) {
    try {
      add_one(set, (*list)[i], i, where);
    } catch (const Error& e) {
      const std::string msg = e.what();
      if (msg.rfind(where, 0) == 0) throw;
      throw Error(where + ": " + msg);  // messages from ConstraintSet name the constraint and field
    }
  }
  return set;
}

ProjectionSettings projection_settings_from_json(const json& j, const std::string& where, ProjectionSettings s) {
  if (!j.is_object() || !j.contains("settings")) return s;
  const json& o = j["settings"];
  const std::string w = where + ": settings";
  if (!o.is_object()) throw Error(w + " must be an object");
  check_keys(o, {"method", "combination", "rate", "damping", "tolerance", "max_iterations", "max_step", "max_distance", "reduce_rows"}, w);
  if (o.contains("method")) {
    if (!o["method"].is_string()) throw Error(w + ".method must be a string");
    s.method = projection_method_from_string(o["method"].get<std::string>());
  }
  if (o.contains("combination")) {
    const std::string c = o["combination"].is_string() ? o["combination"].get<std::string>() : "";
    if (c == "cyclic")
      s.combination = ProjectionCombination::Cyclic;
    else if (c == "stacked")
      s.combination = ProjectionCombination::Stacked;
    else
      throw Error(w + ".combination must be \"cyclic\" or \"stacked\"");
  }
  auto positive = [&](const char* key, double& out) {
    if (!o.contains(key)) return;
    out = number(o[key], w + "." + key);
    if (!(out > 0)) throw Error(w + "." + key + " must be > 0");
  };
  positive("rate", s.rate);
  positive("tolerance", s.tolerance);
  if (o.contains("damping")) {
    s.damping = number(o["damping"], w + ".damping");
    if (s.damping < 0) throw Error(w + ".damping must be >= 0");
  }
  if (o.contains("max_step")) s.max_step = number(o["max_step"], w + ".max_step");
  if (o.contains("max_distance")) s.max_distance = number(o["max_distance"], w + ".max_distance");
  if (o.contains("reduce_rows")) {
    if (!o["reduce_rows"].is_boolean()) throw Error(w + ".reduce_rows must be true or false");
    s.reduce_rows = o["reduce_rows"].get<bool>();
  }
  if (o.contains("max_iterations")) {
    if (!o["max_iterations"].is_number_integer() || o["max_iterations"].get<long>() < 1)
      throw Error(w + ".max_iterations must be an integer >= 1");
    s.max_iterations = o["max_iterations"].get<int>();
  }
  return s;
}

json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open file");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw Error(path + ": invalid JSON (" + std::string(e.what()) + ")");
  }
}

}  // namespace vcmp
