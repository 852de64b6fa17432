#include "vcmp/io/problem.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "vcmp/io/robot_loader.hpp"

#ifndef VCMP_SOURCE_EXAMPLE_DIR
#define VCMP_SOURCE_EXAMPLE_DIR ""
#endif
#ifndef VCMP_INSTALL_EXAMPLE_DIR
#define VCMP_INSTALL_EXAMPLE_DIR ""
#endif

namespace vcmp {

namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

/// A JSON node with its location ("file: field a.b[2]") for error messages.
struct Node {
  const json& j;
  std::string file, path;
  std::string where() const { return file + ": " + (path.empty() ? "top level" : "field '" + path + "'"); }
  [[noreturn]] void fail(const std::string& why) const { throw Error(where() + " " + why); }
  Node operator[](const std::string& key) const { return {j.at(key), file, path.empty() ? key : path + "." + key}; }
  Node at(std::size_t i) const { return {j.at(i), file, path + "[" + std::to_string(i) + "]"}; }
  bool has(const std::string& key) const { return j.is_object() && j.contains(key); }
  void object(std::initializer_list<const char*> allowed) const {
    if (!j.is_object()) fail("must be an object");
    for (const auto& [k, v] : j.items()) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || k == a;
      if (!ok) {
        std::string list;
        for (const char* a : allowed) list += std::string(list.empty() ? "" : ", ") + a;
        throw Error(where() + " has unknown key '" + k + "' (allowed: " + list + ")");
      }
    }
  }
  Node need(const std::string& key) const {
    if (!has(key)) fail("is missing the required key '" + key + "'");
    return (*this)[key];
  }
  double number() const {
    if (!j.is_number()) fail("must be a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail("must be finite");
    return v;
  }
  long integer() const {
    if (!j.is_number_integer()) fail("must be an integer");
    return j.get<long>();
  }
  bool boolean() const {
    if (!j.is_boolean()) fail("must be true or false");
    return j.get<bool>();
  }
  std::string string() const {
    if (!j.is_string()) fail("must be a string");
    return j.get<std::string>();
  }
  std::vector<double> numbers(int size = -1) const {
    if (!j.is_array()) fail("must be an array of numbers");
    if (size >= 0 && static_cast<int>(j.size()) != size)
      fail("must have " + std::to_string(size) + " values, has " + std::to_string(j.size()));
    std::vector<double> v;
    for (std::size_t i = 0; i < j.size(); ++i) v.push_back(at(i).number());
    return v;
  }
  std::size_t array() const {
    if (!j.is_array()) fail("must be an array");
    return j.size();
  }
};

Vec3d vec3(const Node& n) {
  const auto v = n.numbers(3);
  return {v[0], v[1], v[2]};
}
std::array<double, 4> quat(const Node& n) {
  const auto v = n.numbers(4);
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  if (std::abs(norm - 1) > 1e-3) n.fail("is not a unit quaternion (norm " + std::to_string(norm) + ")");
  return {v[0] / norm, v[1] / norm, v[2] / norm, v[3] / norm};
}
std::array<double, 6> bounds6(const Node& n) {
  const auto v = n.numbers(6);
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}
/// {"position": [3], "orientation_wxyz": [4]} (both optional: identity).
Transformd pose(const Node& n) {
  n.object({"position", "orientation_wxyz"});
  const Vec3d p = n.has("position") ? vec3(n["position"]) : Vec3d{0, 0, 0};
  const auto q = n.has("orientation_wxyz") ? quat(n["orientation_wxyz"]) : std::array<double, 4>{1, 0, 0, 0};
  return from_quaternion_xyz(q, p);
}
/// [qw, qx, qy, qz, x, y, z] as in the McVAMP files.
Transformd pose7(const Node& n) {
  const auto v = n.numbers(7);
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  if (std::abs(norm - 1) > 1e-3) n.fail("does not start with a unit quaternion (norm " + std::to_string(norm) + ")");
  return from_quaternion_xyz({v[0] / norm, v[1] / norm, v[2] / norm, v[3] / norm}, {v[4], v[5], v[6]});
}

json read_json(const std::string& path, const std::string& what) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open " + what + " '" + path + "'");
  try {
    return json::parse(in);
  } catch (const json::parse_error& e) {
    throw Error(path + ": malformed JSON: " + e.what());
  }
}

// "${VCMP_SHARED_DIR}/..." names the read-only data folder: the environment variable
// VCMP_SHARED_DIR, else ../shared beside the source tree.
std::string shared_directory() {
  if (const char* env = std::getenv("VCMP_SHARED_DIR"); env && *env) return env;
  if (*VCMP_SOURCE_EXAMPLE_DIR) {
    const fs::path d = (fs::path(VCMP_SOURCE_EXAMPLE_DIR) / ".." / ".." / "shared").lexically_normal();
    if (fs::is_directory(d)) return d.string();
  }
  throw Error("a path uses ${VCMP_SHARED_DIR}, but the environment variable VCMP_SHARED_DIR is not set");
}

std::string resolve(const std::string& base, const std::string& p) {
  static const std::string kShared = "${VCMP_SHARED_DIR}";
  if (p.rfind(kShared, 0) == 0) return (fs::path(shared_directory()).string() + p.substr(kShared.size()));
  if (p.empty() || fs::path(p).is_absolute()) return p;
  return (fs::path(base) / p).lexically_normal().string();
}

void add_obstacles(Environment& env, const Node& n) {
  n.object({"cuboids", "spheres", "capsules", "cylinders", "schema", "units", "frame", "quaternion_convention", "description"});
  auto name_of = [](const Node& o) { return o.has("name") ? o["name"].string() : std::string(); };
  if (n.has("cuboids")) {
    const Node list = n["cuboids"];
    for (std::size_t i = 0; i < list.array(); ++i) {
      const Node o = list.at(i);
      o.object({"name", "center", "half_extents", "orientation_wxyz", "source_full_extents"});
      const Vec3d h = vec3(o.need("half_extents"));
      if (!(h.x > 0 && h.y > 0 && h.z > 0)) o["half_extents"].fail("must be positive");
      env.add_cuboid(name_of(o), vec3(o.need("center")), h,
                     o.has("orientation_wxyz") ? quat(o["orientation_wxyz"]) : std::array<double, 4>{1, 0, 0, 0});
    }
  }
  if (n.has("spheres")) {
    const Node list = n["spheres"];
    for (std::size_t i = 0; i < list.array(); ++i) {
      const Node o = list.at(i);
      o.object({"name", "center", "radius"});
      const double r = o.need("radius").number();
      if (!(r > 0)) o["radius"].fail("must be positive");
      env.add_sphere(name_of(o), vec3(o.need("center")), r);
    }
  }
  if (n.has("capsules")) {
    const Node list = n["capsules"];
    for (std::size_t i = 0; i < list.array(); ++i) {
      const Node o = list.at(i);
      o.object({"name", "from", "to", "radius"});
      const double r = o.need("radius").number();
      if (!(r > 0)) o["radius"].fail("must be positive");
      env.add_capsule(name_of(o), vec3(o.need("from")), vec3(o.need("to")), r);
    }
  }
  if (n.has("cylinders")) {
    const Node list = n["cylinders"];
    for (std::size_t i = 0; i < list.array(); ++i) {
      const Node o = list.at(i);
      o.object({"name", "center", "orientation_wxyz", "radius", "half_length"});
      const double r = o.need("radius").number(), h = o.need("half_length").number();
      if (!(r > 0)) o["radius"].fail("must be positive");
      if (!(h > 0)) o["half_length"].fail("must be positive");
      env.add_cylinder(name_of(o), vec3(o.need("center")),
                       o.has("orientation_wxyz") ? quat(o["orientation_wxyz"]) : std::array<double, 4>{1, 0, 0, 0}, r, h);
    }
  }
}

Attachment attachment(const Node& o, const Model& m) {
  o.object({"name", "link", "offset", "spheres", "touch_links"});
  Attachment a;
  a.name = o.has("name") ? o["name"].string() : "attachment";
  a.frame = o.need("link").string();
  if (!m.has_frame(a.frame)) o["link"].fail("names frame '" + a.frame + "', which robot '" + m.name + "' does not have");
  if (o.has("offset")) a.offset = pose(o["offset"]);
  const Node s = o.need("spheres");
  if (s.array() == 0) s.fail("must hold at least one sphere");
  for (std::size_t i = 0; i < s.array(); ++i) {
    const Node e = s.at(i);
    e.object({"center", "radius"});
    const double r = e.need("radius").number();
    if (!(r > 0)) e["radius"].fail("must be positive");
    a.spheres.emplace_back(vec3(e.need("center")), r);
  }
  if (o.has("touch_links")) {
    const Node t = o["touch_links"];
    for (std::size_t i = 0; i < t.array(); ++i) a.touch_links.push_back(t.at(i).string());
  }
  return a;
}

void add_constraint(ConstraintSet& cs, const Node& o, std::size_t index) {
  const std::string type = o.need("type").string();
  const std::string name = o.has("name") ? o["name"].string() : type + "[" + std::to_string(index) + "]";
  auto offset = [&] { return o.has("offset") ? pose(o["offset"]) : Transformd::identity(); };
  try {
    if (type == "task_space") {
      o.object({"type", "name", "frame", "offset", "reference", "lower", "upper"});
      cs.add_task_space(name, o.need("frame").string(), offset(), o.has("reference") ? pose(o["reference"]) : Transformd::identity(),
                        bounds6(o.need("lower")), bounds6(o.need("upper")));
    } else if (type == "fixed_pose") {
      o.object({"type", "name", "frame", "offset", "pose"});
      cs.add_fixed_pose(name, o.need("frame").string(), offset(), pose(o.need("pose")));
    } else if (type == "relative_pose") {
      o.object({"type", "name", "frame", "relative_to", "target", "lower", "upper"});
      cs.add_relative_pose(name, o.need("frame").string(), o.need("relative_to").string(),
                           o.has("target") ? pose(o["target"]) : Transformd::identity(), bounds6(o.need("lower")),
                           bounds6(o.need("upper")));
    } else if (type == "com_polygon") {
      o.object({"type", "name", "polygon"});
      const Node p = o.need("polygon");
      std::vector<std::array<double, 2>> poly;
      for (std::size_t i = 0; i < p.array(); ++i) {
        const auto v = p.at(i).numbers(2);
        poly.push_back({v[0], v[1]});
      }
      cs.add_com_polygon(name, std::move(poly));
    } else if (type == "distance") {
      o.object({"type", "name", "frame_a", "point_a", "frame_b", "point_b", "length", "min", "max"});
      double lo = 0, hi = 0;
      if (o.has("length")) {
        lo = hi = o["length"].number();
      } else {
        lo = o.need("min").number();
        hi = o.need("max").number();
      }
      cs.add_distance(name, o.need("frame_a").string(), o.has("point_a") ? vec3(o["point_a"]) : Vec3d{0, 0, 0}, o.need("frame_b").string(),
                      o.has("point_b") ? vec3(o["point_b"]) : Vec3d{0, 0, 0}, lo, hi);
    } else {
      o["type"].fail("is '" + type + "'; expected task_space, fixed_pose, relative_pose, com_polygon or distance");
    }
  } catch (const Error& e) {
    const std::string msg = e.what();
    if (msg.rfind(o.file, 0) == 0) throw;
    throw Error(o.where() + ": " + msg);
  }
}

struct Settable {
  const char* key;
  enum Kind { Real, Int, Bool } kind;
  void* target;
};

std::vector<Settable> settables(Problem& p) {
  auto& s = p.settings;
  auto& o = p.projection;
  return {{"range", Settable::Real, &s.range},
          {"resolution", Settable::Real, &s.resolution},
          {"max_iterations", Settable::Int, &s.max_iterations},
          {"time_limit", Settable::Real, &s.time_limit},
          {"seed", Settable::Int, &s.seed},
          {"two_stage", Settable::Bool, &s.two_stage},
          {"perturbation", Settable::Real, &s.perturbation},
          {"spacing_factor", Settable::Real, &s.spacing_factor},
          {"refine_ratio", Settable::Real, &s.refine_ratio},
          {"max_edge_points", Settable::Int, &s.max_edge_points},
          {"dynamic_domain", Settable::Bool, &s.dynamic_domain},
          {"domain_radius", Settable::Real, &s.domain_radius},
          {"domain_alpha", Settable::Real, &s.domain_alpha},
          {"balance", Settable::Bool, &s.balance},
          {"simplify", Settable::Bool, &s.simplify},
          {"simplify_attempts", Settable::Int, &s.simplify_attempts},
          {"projection.tolerance", Settable::Real, &o.tolerance},
          {"projection.check_tolerance", Settable::Real, &o.check_tolerance},
          {"projection.max_iterations", Settable::Int, &o.max_iterations},
          {"projection.damping", Settable::Real, &o.damping},
          {"projection.max_step", Settable::Real, &o.max_step},
          {"projection.seed_distance", Settable::Real, &p.seed_distance}};
}

void set_value(const Settable& s, const json& v, const std::string& where) {
  switch (s.kind) {
    case Settable::Real:
      if (!v.is_number() || !std::isfinite(v.get<double>())) throw Error(where + " must be a finite number");
      *static_cast<double*>(s.target) = v.get<double>();
      break;
    case Settable::Int:
      if (!v.is_number_integer()) throw Error(where + " must be an integer");
      if (std::string(s.key) == "seed") {
        if (v.get<long long>() < 0) throw Error(where + " must be >= 0");
        *static_cast<std::uint64_t*>(s.target) = v.get<std::uint64_t>();
      } else if (std::string(s.key) == "max_iterations") {
        *static_cast<long*>(s.target) = v.get<long>();
      } else {
        *static_cast<int*>(s.target) = v.get<int>();
      }
      break;
    case Settable::Bool:
      if (!v.is_boolean()) throw Error(where + " must be true or false");
      *static_cast<bool*>(s.target) = v.get<bool>();
      break;
  }
}

void read_settings(Problem& p, const Node& n, const std::string& prefix) {
  if (!n.j.is_object()) n.fail("must be an object");
  auto table = settables(p);
  for (const auto& [k, v] : n.j.items()) {
    const std::string key = prefix + k;
    const Settable* found = nullptr;
    for (const auto& s : table)
      if (key == s.key) found = &s;
    if (!found) throw Error(n.where() + " has unknown key '" + k + "'");
    set_value(*found, v, n.file + ": field '" + n.path + "." + k + "'");
  }
}

void check_projection(const Problem& p, const std::string& where) {
  const auto& o = p.projection;
  auto bad = [&](const char* k, const char* why) { throw Error(where + ": setting 'projection." + std::string(k) + "' " + why); };
  if (!(o.tolerance > 0)) bad("tolerance", "must be positive");
  if (!(o.check_tolerance >= o.tolerance)) bad("check_tolerance", "must be at least projection.tolerance");
  if (o.max_iterations < 1) bad("max_iterations", "must be at least 1");
  if (!(o.damping >= 0)) bad("damping", "must be >= 0");
  if (!(o.max_step > 0)) bad("max_step", "must be positive");
  if (!(p.seed_distance >= 0)) bad("seed_distance", "must be >= 0");
}

/// Projects a start/goal onto the manifold if needed and checks it; throws naming the culprit.
std::vector<double> prepare_endpoint(const Problem& p, const std::vector<double>& q, const std::string& what) {
  p.model->check_configuration(q, what);
  std::vector<double> out = q;
  auto space = p.space<float>();
  if (p.constraints) {
    const auto before = violations(*p.constraints, q);
    bool ok = true;
    for (double v : before) ok = ok && v <= p.projection.check_tolerance;
    if (!ok) {
      std::vector<float> f(q.begin(), q.end());
      const bool conv = space->project(f.data(), false);
      std::vector<double> g(f.begin(), f.end());
      double moved = 0;
      for (std::size_t j = 0; j < q.size(); ++j) moved += (g[j] - q[j]) * (g[j] - q[j]);
      moved = std::sqrt(moved);
      const auto after = violations(*p.constraints, g);
      std::size_t worst = 0;
      for (std::size_t i = 0; i < before.size(); ++i)
        if (before[i] > before[worst]) worst = i;
      bool holds = conv;
      for (double v : after) holds = holds && v <= p.projection.check_tolerance;
      if (!holds || moved > p.seed_distance)
        throw Error(p.source + ": " + what + " is not near the constraint manifold: constraint '" + (*p.constraints)[worst].name +
                    "' is violated by " + std::to_string(before[worst]) +
                    (holds ? " and projecting it moves it " + std::to_string(moved) + " (more than projection.seed_distance)"
                           : " and projection did not converge"));
      out = g;
    }
  }
  if (auto r = p.collision->explain(out)) throw Error(p.source + ": " + what + " is invalid: " + r->message);
  return out;
}

void finish(Problem& p, const std::vector<std::string>& overrides) {
  for (const auto& kv : overrides) apply_setting(p, kv);
  try {
    p.settings.check();
  } catch (const Error& e) {
    throw Error(p.source + ": " + e.what());
  }
  check_projection(p, p.source);
  if (!p.environment) p.environment = std::make_shared<Environment>();
  p.collision = std::make_shared<CollisionModel>(p.model, p.environment, p.attachments);
  if (p.constraints && p.constraints->empty()) p.constraints.reset();
  p.start = prepare_endpoint(p, p.start_given, "start");
  p.goal = prepare_endpoint(p, p.goal_given, "goal");
}

// ---- McVAMP importers -------------------------------------------------------------------------
// plane/line: an array of {cuboid_obstacles, eef_transforms (wTr), eef_transforms_ref_frame_w_world
// (rTe), tsr_lower_bound, tsr_upper_bound, problem_start, problem_end[, problem_number, ...]}.
void import_plane_line(Problem& p, const Node& imp, const std::string& base, const std::string& eef) {
  const std::string file = resolve(base, imp.need("problems").string());
  const json data = read_json(file, "McVAMP problem list");
  const Node list{data, file, ""};
  const std::size_t n = list.array();
  const long index = imp.has("index") ? imp["index"].integer() : 0;
  if (index < 0 || static_cast<std::size_t>(index) >= n)
    imp["index"].fail("is " + std::to_string(index) + ", but '" + file + "' has " + std::to_string(n) + " problems");
  const Node o = list.at(static_cast<std::size_t>(index));
  if (!o.j.is_object()) o.fail("must be an object");
  const bool keep = imp.has("keep_orientation") ? imp["keep_orientation"].boolean() : true;
  auto env = std::make_shared<Environment>();
  const Node cubes = o.need("cuboid_obstacles");
  for (std::size_t i = 0; i < cubes.array(); ++i) {
    const auto c = cubes.at(i).numbers(6);
    if (!(c[3] > 0 && c[4] > 0 && c[5] > 0)) cubes.at(i).fail("has a non-positive half extent");
    env->add_cuboid("cuboid_" + std::to_string(i), {c[0], c[1], c[2]}, {c[3], c[4], c[5]});
  }
  p.environment = env;
  auto lo = bounds6(o.need("tsr_lower_bound")), hi = bounds6(o.need("tsr_upper_bound"));
  if (!keep)
    for (int k = 3; k < 6; ++k) lo[k] = -1000, hi[k] = 1000;
  auto cs = std::make_shared<ConstraintSet>(p.model);
  cs->add_task_space("tsr", eef, pose7(o.need("eef_transforms_ref_frame_w_world")), pose7(o.need("eef_transforms")), lo, hi);
  p.constraints = cs;
  p.start_given = o.need("problem_start").numbers(p.model->dof_count());
  p.goal_given = o.need("problem_end").numbers(p.model->dof_count());
}

// maze: problems = array of {problem_start, problem_end, start_eef_pos, goal_eef_pos}; scene =
// {cuboids, attachment {link, offset_in_link, spheres}, task_space_region {eef_to_offset_rTe, world_to_reference_wTr, lower, upper}}.
void import_maze(Problem& p, const Node& imp, const std::string& base, const std::string& eef) {
  const std::string file = resolve(base, imp.need("problems").string());
  const std::string scene_file = resolve(base, imp.need("scene").string());
  const json data = read_json(file, "McVAMP maze problem list");
  const json scene = read_json(scene_file, "McVAMP maze scene");
  const Node list{data, file, ""};
  const long index = imp.has("index") ? imp["index"].integer() : 0;
  if (index < 0 || static_cast<std::size_t>(index) >= list.array())
    imp["index"].fail("is " + std::to_string(index) + ", but '" + file + "' has " + std::to_string(list.array()) + " problems");
  const Node o = list.at(static_cast<std::size_t>(index));
  const Node s{scene, scene_file, ""};
  auto env = std::make_shared<Environment>();
  const Node cubes = s.need("cuboids");
  for (std::size_t i = 0; i < cubes.array(); ++i) {
    const Node c = cubes.at(i);
    env->add_cuboid(c.has("name") ? c["name"].string() : "", vec3(c.need("center")), vec3(c.need("half_extents")),
                    c.has("orientation_wxyz") ? quat(c["orientation_wxyz"]) : std::array<double, 4>{1, 0, 0, 0});
  }
  p.environment = env;
  if (s.has("attachment")) {
    const Node a = s["attachment"];
    Attachment att;
    att.name = "pen";
    att.frame = eef;  // the scene's `link` is prose naming the end effector
    if (a.has("offset_in_link")) {
      const Node off = a["offset_in_link"];
      att.offset = from_quaternion_xyz(quat(off.need("orientation_wxyz")), vec3(off.need("position")));
    }
    const Node sp = a.need("spheres");
    for (std::size_t i = 0; i < sp.array(); ++i) att.spheres.emplace_back(vec3(sp.at(i).need("center")), sp.at(i).need("radius").number());
    p.attachments = {att};
  }
  const Node t = s.need("task_space_region");
  auto rte = t.need("eef_to_offset_rTe"), wtr = t.need("world_to_reference_wTr");
  auto cs = std::make_shared<ConstraintSet>(p.model);
  cs->add_task_space("maze_tsr", eef, from_quaternion_xyz(quat(rte.need("orientation_wxyz")), vec3(rte.need("position"))),
                     from_quaternion_xyz(quat(wtr.need("orientation_wxyz")), vec3(wtr.need("position"))), bounds6(t.need("lower")),
                     bounds6(t.need("upper")));
  p.constraints = cs;
  p.start_given = o.need("problem_start").numbers(p.model->dof_count());
  p.goal_given = o.need("problem_end").numbers(p.model->dof_count());
}

Problem parse(const json& doc, const std::string& source, const std::string& base, const std::vector<std::string>& overrides) {
  Problem p;
  p.source = source;
  const Node root{doc, source, ""};
  root.object({"description", "robot", "joint_limits", "start", "goal", "environment", "attachments", "constraints", "planner",
               "projection", "import"});
  // Robot.
  if (root.has("robot")) {
    const Node r = root["robot"];
    try {
      if (r.j.is_string()) {
        const std::string name = r.string();
        const auto names = builtin_robots();
        const bool builtin = std::find(names.begin(), names.end(), name) != names.end();
        p.model = std::make_shared<Model>(load_robot(builtin ? name : resolve(base, name)));
      } else {
        r.object({"urdf", "srdf"});
        p.model = std::make_shared<Model>(
            load_urdf(resolve(base, r.need("urdf").string()), r.has("srdf") ? resolve(base, r["srdf"].string()) : ""));
      }
    } catch (const Error& e) {
      throw Error(r.where() + ": " + e.what());
    }
  } else if (root.has("import")) {
    p.model = std::make_shared<Model>(load_robot("panda"));
  } else {
    root.fail("is missing the required key 'robot'");
  }
  // Optional {"joint name": [lower, upper]}: narrower (or first) limits, e.g. for a floating base.
  if (root.has("joint_limits")) {
    const Node jl = root["joint_limits"];
    if (!jl.j.is_object()) jl.fail("must be an object {\"joint\": [lower, upper]}");
    auto m = std::make_shared<Model>(*p.model);
    for (auto it = jl.j.begin(); it != jl.j.end(); ++it) {
      const Node e = jl[it.key()];
      const auto v = e.numbers(2);
      if (!(v[0] <= v[1])) e.fail("has lower " + std::to_string(v[0]) + " above upper " + std::to_string(v[1]));
      auto d = std::find_if(m->dofs.begin(), m->dofs.end(), [&](const auto& x) { return x.name == it.key(); });
      if (d == m->dofs.end()) e.fail("names a coordinate that robot '" + m->name + "' does not have");
      d->lower = v[0], d->upper = v[1], d->bounded = true;
    }
    p.model = m;
  }
  const std::string eef = "panda_grasptarget";
  if (root.has("import")) {
    const Node imp = root["import"];
    imp.object({"format", "problems", "scene", "index", "keep_orientation", "end_effector"});
    for (const char* k : {"start", "goal", "environment", "constraints", "attachments"})
      if (root.has(k)) root[k].fail("cannot be given together with 'import' (the imported problem defines it)");
    const std::string e = imp.has("end_effector") ? imp["end_effector"].string() : eef;
    if (!p.model->has_frame(e)) imp["end_effector"].fail("names frame '" + e + "', which the robot does not have");
    const std::string format = imp.need("format").string();
    if (format == "mcvamp-plane" || format == "mcvamp-line") {
      if (imp.has("scene")) imp["scene"].fail("is only used by the mcvamp-maze format");
      import_plane_line(p, imp, base, e);
    } else if (format == "mcvamp-maze") {
      if (imp.has("keep_orientation")) imp["keep_orientation"].fail("is only used by the mcvamp-plane/line formats");
      import_maze(p, imp, base, e);
    } else {
      imp["format"].fail("is '" + format + "'; expected mcvamp-plane, mcvamp-line or mcvamp-maze");
    }
  } else {
    const int n = p.model->dof_count();
    p.start_given = root.need("start").numbers(n);
    p.goal_given = root.need("goal").numbers(n);
    auto env = std::make_shared<Environment>();
    if (root.has("environment")) {
      const Node e = root["environment"];
      if (e.j.is_string()) {
        const std::string f = resolve(base, e.string());
        const json scene = read_json(f, "environment");
        add_obstacles(*env, Node{scene, f, ""});
      } else {
        add_obstacles(*env, e);
      }
    }
    p.environment = env;
    if (root.has("attachments")) {
      const Node a = root["attachments"];
      for (std::size_t i = 0; i < a.array(); ++i) p.attachments.push_back(attachment(a.at(i), *p.model));
    }
    if (root.has("constraints")) {
      const Node c = root["constraints"];
      auto cs = std::make_shared<ConstraintSet>(p.model);
      for (std::size_t i = 0; i < c.array(); ++i) add_constraint(*cs, c.at(i), i);
      p.constraints = cs;
    }
  }
  if (root.has("planner")) read_settings(p, root["planner"], "");
  if (root.has("projection")) read_settings(p, root["projection"], "projection.");
  finish(p, overrides);
  return p;
}

}  // namespace

void apply_setting(Problem& p, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos) throw Error("--set '" + kv + "': expected key=value");
  const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
  for (const auto& s : settables(p)) {
    if (key != s.key) continue;
    json v;
    try {
      v = json::parse(value);
    } catch (const json::parse_error&) {
      throw Error("--set " + key + ": cannot read value '" + value + "'");
    }
    set_value(s, v, "--set " + key);
    return;
  }
  throw Error("--set: unknown setting '" + key + "'");
}

std::string settings_json(const Problem& p) {
  json j = json::object();
  Problem& q = const_cast<Problem&>(p);  // settables() only takes addresses
  for (const auto& s : settables(q)) {
    switch (s.kind) {
      case Settable::Real:
        j[s.key] = *static_cast<const double*>(s.target);
        break;
      case Settable::Int:
        if (std::string(s.key) == "seed")
          j[s.key] = *static_cast<const std::uint64_t*>(s.target);
        else if (std::string(s.key) == "max_iterations")
          j[s.key] = *static_cast<const long*>(s.target);
        else
          j[s.key] = *static_cast<const int*>(s.target);
        break;
      case Settable::Bool:
        j[s.key] = *static_cast<const bool*>(s.target);
        break;
    }
  }
  return j.dump();
}

Problem load_problem_string(const std::string& text, const std::string& source, const std::string& base_dir,
                            const std::vector<std::string>& overrides) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    throw Error(source + ": malformed JSON: " + e.what());
  }
  return parse(doc, source, base_dir, overrides);
}

Problem load_problem(const std::string& path, const std::vector<std::string>& overrides) {
  const json doc = read_json(path, "problem file");
  return parse(doc, path, fs::path(path).parent_path().string(), overrides);
}

std::string example_directory() {
  if (const char* env = std::getenv("VCMP_EXAMPLE_DIR"); env && *env) return env;
  for (const char* dir : {VCMP_SOURCE_EXAMPLE_DIR, VCMP_INSTALL_EXAMPLE_DIR})
    if (*dir && fs::is_directory(dir)) return dir;
  throw Error("cannot find the example directory (set VCMP_EXAMPLE_DIR)");
}

std::vector<std::vector<double>> read_result_path(const std::string& path, const std::string& key) {
  const json doc = read_json(path, "result file");
  const Node root{doc, path, ""};
  if (!root.j.is_object()) root.fail("must be an object");
  const Node list = root.has(key) ? root[key] : root.need("path");
  std::vector<std::vector<double>> out;
  for (std::size_t i = 0; i < list.array(); ++i) out.push_back(list.at(i).numbers());
  return out;
}

}  // namespace vcmp
