#include "vcmp/io/scene.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

namespace vcmp {
namespace {

using json = nlohmann::json;

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

void only_keys(const json& o, const std::string& where, const std::vector<std::string>& allowed) {
  if (!o.is_object()) throw Error(where + " must be a JSON object");
  for (const auto& [key, value] : o.items())
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
      throw Error(where + ": unknown key '" + key + "' (expected one of: " + join(allowed) + ")");
}

const json& need(const json& o, const std::string& key, const std::string& where) {
  if (!o.contains(key)) throw Error(where + ": missing '" + key + "'");
  return o.at(key);
}

double number(const json& v, const std::string& where) {
  if (!v.is_number()) throw Error(where + " must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw Error(where + " is not a finite number");
  return d;
}

std::vector<double> numbers(const json& v, std::size_t n, const std::string& where) {
  if (!v.is_array() || v.size() != n) throw Error(where + " must be an array of " + std::to_string(n) + " numbers");
  std::vector<double> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(number(v[i], where + "[" + std::to_string(i) + "]"));
  return out;
}

Vec3d vec3(const json& v, const std::string& where) {
  const auto a = numbers(v, 3, where);
  return {a[0], a[1], a[2]};
}

std::array<double, 4> quat(const json& v, const std::string& where) {
  const auto a = numbers(v, 4, where);
  return {a[0], a[1], a[2], a[3]};
}

const json& list(const json& doc, const char* key, const std::string& where) {
  const json& l = doc.at(key);
  if (!l.is_array()) throw Error(where + ": '" + key + "' must be an array");
  return l;
}

std::string name_of(const json& o, const std::string& where) {
  if (!o.contains("name")) return "";
  if (!o["name"].is_string()) throw Error(where + ".name must be a string");
  return o["name"].get<std::string>();
}

// Runs an Environment builder call, prefixing its error with the JSON location.
template <class F>
void build(const std::string& where, F&& f) {
  try {
    f();
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
}

void read_obstacles(const json& doc, const std::string& where, Environment& env, bool strict_items) {
  if (doc.contains("spheres")) {
    const json& l = list(doc, "spheres", where);
    for (std::size_t i = 0; i < l.size(); ++i) {
      const std::string w = where + ": spheres[" + std::to_string(i) + "]";
      if (strict_items) only_keys(l[i], w, {"name", "center", "radius"});
      build(w, [&] {
        env.add_sphere(name_of(l[i], w), vec3(need(l[i], "center", w), w + ".center"), number(need(l[i], "radius", w), w + ".radius"));
      });
    }
  }
  if (doc.contains("capsules")) {
    const json& l = list(doc, "capsules", where);
    for (std::size_t i = 0; i < l.size(); ++i) {
      const std::string w = where + ": capsules[" + std::to_string(i) + "]";
      if (strict_items) only_keys(l[i], w, {"name", "a", "b", "radius"});
      build(w, [&] {
        env.add_capsule(name_of(l[i], w), vec3(need(l[i], "a", w), w + ".a"), vec3(need(l[i], "b", w), w + ".b"),
                        number(need(l[i], "radius", w), w + ".radius"));
      });
    }
  }
  if (doc.contains("cylinders")) {
    const json& l = list(doc, "cylinders", where);
    for (std::size_t i = 0; i < l.size(); ++i) {
      const std::string w = where + ": cylinders[" + std::to_string(i) + "]";
      const json& o = l[i];
      if (strict_items) only_keys(o, w, {"name", "center", "axis", "orientation_wxyz", "radius", "half_length"});
      if (o.contains("axis") && o.contains("orientation_wxyz")) throw Error(w + ": give either 'axis' or 'orientation_wxyz', not both");
      build(w, [&] {
        const Vec3d c = vec3(need(o, "center", w), w + ".center");
        const double r = number(need(o, "radius", w), w + ".radius");
        const double h = number(need(o, "half_length", w), w + ".half_length");
        if (o.contains("orientation_wxyz"))
          env.add_cylinder(name_of(o, w), c, quat(o["orientation_wxyz"], w + ".orientation_wxyz"), r, h);
        else
          env.add_cylinder(name_of(o, w), c, o.contains("axis") ? vec3(o["axis"], w + ".axis") : Vec3d{0, 0, 1}, r, h);
      });
    }
  }
  if (doc.contains("cuboids")) {
    const json& l = list(doc, "cuboids", where);
    for (std::size_t i = 0; i < l.size(); ++i) {
      const std::string w = where + ": cuboids[" + std::to_string(i) + "]";
      const json& o = l[i];
      if (strict_items)
        only_keys(o, w, {"name", "center", "half_extents", "orientation_wxyz"});
      else
        only_keys(o, w, {"name", "center", "half_extents", "orientation_wxyz", "source_full_extents"});
      build(w, [&] {
        env.add_cuboid(
            name_of(o, w), vec3(need(o, "center", w), w + ".center"), vec3(need(o, "half_extents", w), w + ".half_extents"),
            o.contains("orientation_wxyz") ? quat(o["orientation_wxyz"], w + ".orientation_wxyz") : std::array<double, 4>{1, 0, 0, 0});
      });
    }
  }
}

Transformd pose_of(const json& o, const std::string& w) {
  only_keys(o, w, {"position", "orientation_wxyz"});
  const Vec3d p = o.contains("position") ? vec3(o["position"], w + ".position") : Vec3d{0, 0, 0};
  std::array<double, 4> q{1, 0, 0, 0};
  if (o.contains("orientation_wxyz")) {
    q = quat(o["orientation_wxyz"], w + ".orientation_wxyz");
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::abs(n - 1) > 1e-6) throw Error(w + ".orientation_wxyz has norm " + std::to_string(n) + "; it must be a unit quaternion");
    for (double& v : q) v /= n;
  }
  return from_quaternion_xyz(q, p);
}

std::vector<std::pair<Vec3d, double>> sphere_list(const json& l, const std::string& w) {
  if (!l.is_array()) throw Error(w + " must be an array");
  std::vector<std::pair<Vec3d, double>> out;
  for (std::size_t i = 0; i < l.size(); ++i) {
    const std::string ws = w + "[" + std::to_string(i) + "]";
    only_keys(l[i], ws, {"center", "radius"});
    const double r = number(need(l[i], "radius", ws), ws + ".radius");
    if (!(r > 0)) throw Error(ws + ".radius = " + std::to_string(r) + " must be positive");
    out.emplace_back(vec3(need(l[i], "center", ws), ws + ".center"), r);
  }
  return out;
}

bool has_schema(const json& doc, const std::string& prefix) {
  return doc.is_object() && doc.contains("schema") && doc["schema"].is_string() && doc["schema"].get<std::string>().rfind(prefix, 0) == 0;
}

const std::vector<std::string> kSceneKeys{"schema", "name", "description", "spheres", "capsules", "cylinders", "cuboids", "attachments"};
const std::vector<std::string> kMazeKeys{"schema",     "units",   "frame",      "quaternion_convention",
                                         "provenance", "cuboids", "attachment", "task_space_region"};

json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read scene file '" + path + "'");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {
    throw Error(path + ": malformed JSON: " + e.what());
  }
}

// "file.json#scene" -> ("file.json", "scene").
std::pair<std::string, std::string> split_fragment(const std::string& path) {
  const auto hash = path.rfind('#');
  if (hash == std::string::npos || std::filesystem::exists(path)) return {path, ""};
  return {path.substr(0, hash), path.substr(hash + 1)};
}

// The scene object of an embedded-scenes document.
const json& embedded_scene(const json& doc, const std::string& scene, const std::string& where) {
  const json& scenes = need(doc, "scenes", where);
  std::vector<std::string> names;
  for (const auto& [k, v] : scenes.items()) names.push_back(k);
  if (scene.empty()) throw Error(where + " holds several scenes; pick one as '" + where + "#<scene>' (scenes: " + join(names) + ")");
  if (!scenes.contains(scene)) throw Error(where + " has no scene '" + scene + "' (scenes: " + join(names) + ")");
  return scenes[scene];
}

Environment embedded_environment(const json& doc, const std::string& scene, const std::string& where, const std::string& path) {
  const json& s = embedded_scene(doc, scene, where);
  const std::string w = where + "#" + scene;
  Environment env;
  if (s.contains("scene") && s["scene"].is_string() && !s.contains("cuboids") && !s.contains("spheres")) {
    // Refers to another file in the same folder ("maze_scene.json in this folder ...").
    std::string ref = s["scene"].get<std::string>();
    ref = ref.substr(0, ref.find(' '));
    return load_scene_file((std::filesystem::path(path).parent_path() / ref).string());
  }
  read_obstacles(s, w, env, false);
  return env;
}

Environment boxes_from_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read scene file '" + path + "'");
  Environment env;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::stringstream ss(line);
    std::vector<double> v;
    std::string item;
    while (std::getline(ss, item, ',')) {
      std::size_t used = 0;
      double d = 0;
      try {
        d = std::stod(item, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0) throw Error(path + ":" + std::to_string(line_no) + ": '" + item + "' is not a number");
      v.push_back(d);
    }
    if (v.size() != 6) throw Error(path + ":" + std::to_string(line_no) + ": expected 6 numbers (cx, cy, cz, dx, dy, dz)");
    const std::string w = path + ":" + std::to_string(line_no);
    build(w, [&] { env.add_cuboid("box" + std::to_string(env.size()), {v[0], v[1], v[2]}, {v[3] / 2, v[4] / 2, v[5] / 2}); });
  }
  return env;
}

}  // namespace

Environment environment_from_json(const json& doc, const std::string& where) {
  Environment env;
  if (has_schema(doc, "mcvamp-maze-scene")) {
    only_keys(doc, where, kMazeKeys);
    read_obstacles(doc, where, env, false);
    return env;
  }
  if (has_schema(doc, "mcvamp-embedded-scenes")) return embedded_environment(doc, "", where, where);
  only_keys(doc, where, kSceneKeys);
  if (doc.contains("schema") && (!doc["schema"].is_string() || doc["schema"].get<std::string>() != "vcmp-scene/1"))
    throw Error(where + ": unknown schema " + doc["schema"].dump() + " (expected \"vcmp-scene/1\")");
  read_obstacles(doc, where, env, true);
  return env;
}

std::vector<Attachment> attachments_from_json(const json& doc, const Model& model, const std::string& where) {
  std::vector<Attachment> out;
  auto check_frame = [&](const Attachment& a, const std::string& w) {
    if (!model.has_frame(a.frame)) throw Error(w + ": robot '" + model.name + "' has no frame named '" + a.frame + "'");
  };
  if (has_schema(doc, "mcvamp-maze-scene")) {
    if (!doc.contains("attachment")) return out;
    const std::string w = where + ": attachment";
    const json& a = doc["attachment"];
    only_keys(a, w, {"link", "offset_in_link", "spheres", "capsule_equivalent", "notes"});
    Attachment at;
    at.name = "pen";
    const json& link = need(a, "link", w);
    if (!link.is_string()) throw Error(w + ".link must be a string");
    at.frame = link.get<std::string>().substr(0, link.get<std::string>().find(' '));  // "panda_grasptarget (prose...)"
    check_frame(at, w + ".link");
    if (a.contains("offset_in_link")) at.offset = pose_of(a["offset_in_link"], w + ".offset_in_link");
    at.spheres = sphere_list(need(a, "spheres", w), w + ".spheres");
    out.push_back(at);
    return out;
  }
  if (!doc.is_object() || !doc.contains("attachments")) return out;
  const json& l = doc["attachments"];
  if (!l.is_array()) throw Error(where + ": 'attachments' must be an array");
  for (std::size_t i = 0; i < l.size(); ++i) {
    const std::string w = where + ": attachments[" + std::to_string(i) + "]";
    const json& a = l[i];
    only_keys(a, w, {"name", "frame", "link", "offset", "spheres", "touch_links"});
    Attachment at;
    at.name = name_of(a, w);
    if (at.name.empty()) at.name = "attachment" + std::to_string(i);
    // "link" is accepted as another name for "frame" (older problem files).
    if (a.contains("frame") && a.contains("link")) throw Error(w + ": give either 'frame' or 'link', not both");
    const char* key = a.contains("link") ? "link" : "frame";
    const json& f = need(a, key, w);
    if (!f.is_string()) throw Error(w + "." + key + " must be a string");
    at.frame = f.get<std::string>();
    check_frame(at, w + "." + key);
    if (a.contains("offset")) at.offset = pose_of(a["offset"], w + ".offset");
    at.spheres = sphere_list(need(a, "spheres", w), w + ".spheres");
    if (a.contains("touch_links")) {
      const json& t = a["touch_links"];
      if (!t.is_array()) throw Error(w + ".touch_links must be an array of link names");
      for (std::size_t k = 0; k < t.size(); ++k) {
        if (!t[k].is_string()) throw Error(w + ".touch_links[" + std::to_string(k) + "] must be a string");
        at.touch_links.push_back(t[k].get<std::string>());
      }
    }
    out.push_back(at);
  }
  // Touch links must be robot links or other attachments of this scene.
  for (std::size_t i = 0; i < out.size(); ++i)
    for (const auto& t : out[i].touch_links) {
      const bool other = std::any_of(out.begin(), out.end(), [&](const Attachment& a) { return a.name == t; });
      if (!model.has_frame(t) && !other)
        throw Error(where + ": attachments[" + std::to_string(i) + "].touch_links names '" + t + "', which is neither a link of robot '" +
                    model.name + "' nor an attachment");
    }
  return out;
}

Environment load_scene_file(const std::string& spec) {
  const auto [path, scene] = split_fragment(spec);
  if (std::filesystem::path(path).extension() == ".txt") return boxes_from_text(path);
  const json doc = read_json(path);
  if (has_schema(doc, "mcvamp-embedded-scenes")) return embedded_environment(doc, scene, path, path);
  if (!scene.empty()) throw Error(spec + ": '#" + scene + "' selects a scene, but '" + path + "' is not a file of several scenes");
  return environment_from_json(doc, path);
}

std::vector<Attachment> load_scene_attachments(const std::string& spec, const Model& model) {
  const auto [path, scene] = split_fragment(spec);
  if (std::filesystem::path(path).extension() == ".txt") return {};
  const json doc = read_json(path);
  if (has_schema(doc, "mcvamp-embedded-scenes")) {
    const json& s = embedded_scene(doc, scene, path);
    if (s.contains("scene") && s["scene"].is_string() && !s.contains("cuboids") && !s.contains("spheres")) {
      std::string ref = s["scene"].get<std::string>();
      ref = ref.substr(0, ref.find(' '));
      return load_scene_attachments((std::filesystem::path(path).parent_path() / ref).string(), model);
    }
    return {};
  }
  return attachments_from_json(doc, model, path);
}

}  // namespace vcmp
