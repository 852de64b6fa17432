#include "vcmp/io/problem.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "vcmp/io/constraints.hpp"
#include "vcmp/io/robot_loader.hpp"
#include "vcmp/io/scene.hpp"

#ifndef VCMP_SOURCE_EXAMPLE_DIR
#define VCMP_SOURCE_EXAMPLE_DIR ""
#endif
#ifndef VCMP_INSTALL_EXAMPLE_DIR
#define VCMP_INSTALL_EXAMPLE_DIR ""
#endif

namespace vcmp {

struct LoadCache::Impl {
  std::mutex mu;
  std::map<std::string, std::shared_ptr<const nlohmann::json>> files;
  std::map<std::string, std::shared_ptr<const Model>> robots;
};
LoadCache::LoadCache() : impl_(std::make_unique<Impl>()) {}
LoadCache::~LoadCache() = default;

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
  } catch (const json::exception& e) {
    throw Error(path + ": malformed JSON: " + e.what());
  }
}

/// The cache's entry for key, made by make() when missing (under the cache's lock).
template <class T, class Make>
std::shared_ptr<const T> cached(LoadCache& cache, std::map<std::string, std::shared_ptr<const T>>& entries, const std::string& key,
                                Make&& make) {
  std::lock_guard<std::mutex> lock(cache.impl().mu);
  auto& slot = entries[key];
  if (!slot) slot = std::make_shared<const T>(make());
  return slot;
}

/// read_json, parsed once per cache.
std::shared_ptr<const json> read_json_shared(const std::string& path, const std::string& what, LoadCache* cache) {
  auto load = [&] { return read_json(path, what); };
  return cache ? cached(*cache, cache->impl().files, path, load) : std::make_shared<const json>(load());
}

/// A robot model by key (its files), loaded once per cache.
template <class Load>
std::shared_ptr<const Model> shared_robot(const std::string& key, LoadCache* cache, Load&& load) {
  return cache ? cached(*cache, cache->impl().robots, key, load) : std::make_shared<const Model>(load());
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
          {"partial_extend", Settable::Bool, &s.partial_extend},
          {"partial_min_points", Settable::Int, &s.partial_min_points},
          {"edge_attempts", Settable::Int, &s.edge_attempts},
          {"candidate_iterations", Settable::Int, &s.candidate_iterations},
          {"tangent_steps", Settable::Bool, &s.tangent_steps},
          {"tangent_perturbation", Settable::Bool, &s.tangent_perturbation},
          {"direct_edge", Settable::Bool, &s.direct_edge},
          {"edge_probes", Settable::Bool, &s.edge_probes},
          {"projected_samples", Settable::Bool, &s.projected_samples},
          {"sample_steps", Settable::Int, &s.sample_steps},
          {"projection.tolerance", Settable::Real, &o.tolerance},
          {"projection.check_tolerance", Settable::Real, &o.check_tolerance},
          {"projection.max_iterations", Settable::Int, &o.max_iterations},
          {"projection.damping", Settable::Real, &o.damping},
          {"projection.stacked_damping", Settable::Real, &o.stacked_damping},
          {"projection.max_distance", Settable::Real, &o.max_distance},
          {"projection.max_step", Settable::Real, &o.max_step},
          {"projection.reduce_rows", Settable::Bool, &o.reduce_rows},
          {"projection.centre_width", Settable::Real, &o.centre_width},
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
  if (!(o.stacked_damping >= 0)) bad("stacked_damping", "must be >= 0");
  if (!(o.max_step > 0)) bad("max_step", "must be positive");
  if (!(p.seed_distance >= 0)) bad("seed_distance", "must be >= 0");
  if (!(o.centre_width >= 0)) bad("centre_width", "must be >= 0");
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
      std::size_t stays = 0;  // the constraint left most violated after projection
      for (std::size_t i = 0; i < after.size(); ++i)
        if (after[i] > after[stays]) stays = i;
      if (!holds || moved > p.seed_distance)
        throw Error(p.source + ": " + what + " is not near the constraint manifold: constraint '" + (*p.constraints)[worst].name +
                    "' is violated by " + std::to_string(before[worst]) +
                    (holds ? " and projecting it moves it " + std::to_string(moved) + " (more than projection.seed_distance)"
                           : " and projection did not converge: after projection, constraint '" + (*p.constraints)[stays].name +
                                 "' stays violated by " + std::to_string(after[stays]) + " (tolerance " +
                                 std::to_string(p.projection.check_tolerance) + ")"));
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
void import_plane_line(Problem& p, const Node& imp, const std::string& base, const std::string& eef, LoadCache* cache) {
  const std::string file = resolve(base, imp.need("problems").string());
  const auto data = read_json_shared(file, "McVAMP problem list", cache);
  const Node list{*data, file, ""};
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
void import_maze(Problem& p, const Node& imp, const std::string& base, const std::string& eef, LoadCache* cache) {
  const std::string file = resolve(base, imp.need("problems").string());
  const std::string scene_file = resolve(base, imp.need("scene").string());
  const auto data = read_json_shared(file, "McVAMP maze problem list", cache);
  const auto scene = read_json_shared(scene_file, "McVAMP maze scene", cache);
  const Node list{*data, file, ""};
  const long index = imp.has("index") ? imp["index"].integer() : 0;
  if (index < 0 || static_cast<std::size_t>(index) >= list.array())
    imp["index"].fail("is " + std::to_string(index) + ", but '" + file + "' has " + std::to_string(list.array()) + " problems");
  const Node o = list.at(static_cast<std::size_t>(index));
  const Node s{*scene, scene_file, ""};
  try {
    p.environment = std::make_shared<Environment>(environment_from_json(*scene, scene_file));  // the scene parsed above
    p.attachments = attachments_from_json(*scene, *p.model, scene_file);
  } catch (const Error& e) {
    throw Error(imp["scene"].where() + ": " + e.what());
  }
  for (auto& att : p.attachments) att.frame = eef;  // the scene's `link` is prose naming the end effector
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

Problem parse(const json& doc, const std::string& source, const std::string& base, const std::vector<std::string>& overrides,
              LoadCache* cache = nullptr) {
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
        const std::string spec = builtin ? name : resolve(base, name);
        p.model = shared_robot("robot:" + spec, cache, [&] { return load_robot(spec); });
      } else {
        r.object({"urdf", "srdf", "floating_base"});
        const std::string urdf = resolve(base, r.need("urdf").string()), srdf = r.has("srdf") ? resolve(base, r["srdf"].string()) : "";
        if (r.has("floating_base")) {
          // A floating joint "floating_base" from "world" to the named root link (for URDFs that leave it out, e.g. G1's).
          const std::string root_link = r["floating_base"].string();
          std::ifstream in(urdf);
          if (!in) throw Error("cannot open URDF '" + urdf + "'");
          std::stringstream ss;
          ss << in.rdbuf();
          std::string text = ss.str();
          const auto robot = text.find("<robot");
          if (robot == std::string::npos) throw Error(urdf + ": no <robot> element");
          text.insert(text.find('>', robot) + 1,
                      "<link name=\"world\"/><joint name=\"floating_base\" type=\"floating\"><parent link=\"world\"/>"
                      "<child link=\"" +
                          root_link + "\"/></joint>");
          Model m = load_urdf_string(text, urdf + " (floating base at '" + root_link + "')");
          if (!srdf.empty()) apply_srdf(m, srdf);
          p.model = std::make_shared<Model>(std::move(m));
        } else {
          p.model = shared_robot("urdf:" + urdf + "\nsrdf:" + srdf, cache, [&] { return load_urdf(urdf, srdf); });
        }
      }
    } catch (const Error& e) {
      throw Error(r.where() + ": " + e.what());
    }
  } else if (root.has("import")) {
    p.model = shared_robot("robot:panda", cache, [] { return load_robot("panda"); });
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
      import_plane_line(p, imp, base, e, cache);
    } else if (format == "mcvamp-maze") {
      if (imp.has("keep_orientation")) imp["keep_orientation"].fail("is only used by the mcvamp-plane/line formats");
      import_maze(p, imp, base, e, cache);
    } else {
      imp["format"].fail("is '" + format + "'; expected mcvamp-plane, mcvamp-line or mcvamp-maze");
    }
  } else {
    const int n = p.model->dof_count();
    p.start_given = root.need("start").numbers(n);
    p.goal_given = root.need("goal").numbers(n);
    // Obstacles and attachments: the scene format (docs/scene.md), inline or as a scene file.
    if (root.has("environment")) {
      const Node e = root["environment"];
      try {
        if (e.j.is_string()) {
          const std::string f = resolve(base, e.string());
          p.environment = std::make_shared<Environment>(load_scene_file(f));
          p.attachments = load_scene_attachments(f, *p.model);
        } else {
          p.environment = std::make_shared<Environment>(environment_from_json(e.j, e.where()));
          p.attachments = attachments_from_json(e.j, *p.model, e.where());
        }
      } catch (const Error& err) {
        const std::string msg = err.what();
        if (msg.rfind(source, 0) == 0) throw;
        throw Error(e.where() + ": " + msg);
      }
    }
    if (root.has("attachments")) {
      const Node a = root["attachments"];
      a.array();
      for (auto& att : attachments_from_json(json{{"attachments", a.j}}, *p.model, source)) p.attachments.push_back(std::move(att));
    }
    // The constraint stack: the format of docs/constraints.md.
    if (root.has("constraints") && root["constraints"].array() > 0)
      p.constraints = std::make_shared<ConstraintSet>(constraints_from_json(root["constraints"].j, p.model, source));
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
    } catch (const json::exception&) {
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
                            const std::vector<std::string>& overrides, LoadCache* cache) {
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    throw Error(source + ": malformed JSON: " + e.what());
  }
  return parse(doc, source, base_dir, overrides, cache);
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
