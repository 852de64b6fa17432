// The four projection problems of issue 4, shared by tests/constraint and bench/projection_bench.cpp:
// (a) Panda hand on a plane, (b) Panda hand on a line with fixed orientation, (c) two iiwa 14 arms
// holding a fixed relative pose, (d) Digit: feet fixed, CoM over the support polygon, both Achilles
// loops closed, right hand held in the left-hand frame. Data from ../shared (read at run time).
#pragma once

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/io/robot_loader.hpp"
#include "vcmp/projection/project.hpp"

namespace vcmp::problems {

inline std::string shared_dir() {
#ifdef VCMP_SHARED_DIR
  return VCMP_SHARED_DIR;
#else
  return "../shared";
#endif
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline nlohmann::json read_json(const std::string& path) { return nlohmann::json::parse(read_file(path)); }

/// [qw, qx, qy, qz, x, y, z] with the quaternion normalised (several source quaternions are not unit).
inline Transformd pose7(const std::vector<double>& v) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  return from_quaternion_xyz({v[0] / n, v[1] / n, v[2] / n, v[3] / n}, {v[4], v[5], v[6]});
}

inline std::shared_ptr<const Model> panda() {
  static auto m = std::make_shared<const Model>(load_urdf(shared_dir() + "/robots/panda/panda_spherized.urdf"));
  return m;
}

/// Two iiwa 14 arms (spheres model), left at the origin, right 0.765 m along y; names iiwa_{left,right}_iiwa_*.
inline std::string bimanual_iiwa_urdf() {
  const std::string text = read_file(shared_dir() + "/robots/iiwa14/iiwa14_spheres_collision.urdf");
  const auto body_begin = text.find('>', text.find("<robot")) + 1;
  const auto body_end = text.rfind("</robot>");
  const std::string body = text.substr(body_begin, body_end - body_begin);
  const std::string links_only = body.substr(body.find("<link"));
  auto rename = [](const std::string& s, const std::string& side) {
    return std::regex_replace(s, std::regex("(<link name=\"|<joint name=\"|link=\")([^\"]*)\""), "$1iiwa_" + side + "_$2\"");
  };
  std::string urdf = "<?xml version=\"1.0\"?>\n<robot name=\"bimanual_iiwa\">\n<link name=\"world\"/>\n";
  urdf +=
      "<joint name=\"left_weld\" type=\"fixed\"><parent link=\"world\"/><child link=\"iiwa_left_base\"/>"
      "<origin xyz=\"0 0 0\" rpy=\"0 0 0\"/></joint>\n";
  urdf +=
      "<joint name=\"right_weld\" type=\"fixed\"><parent link=\"world\"/><child link=\"iiwa_right_base\"/>"
      "<origin xyz=\"0 0.765 0\" rpy=\"0 0 0\"/></joint>\n";
  urdf += rename(body, "left") + rename(links_only, "right") + "</robot>\n";
  return urdf;
}

inline std::shared_ptr<const Model> bimanual_iiwa() {
  static auto m = std::make_shared<const Model>(load_urdf_string(bimanual_iiwa_urdf(), "bimanual_iiwa (test)"));
  return m;
}

inline std::shared_ptr<const Model> digit() {
  static auto m = std::make_shared<const Model>(load_urdf(shared_dir() + "/robots/digit/digit_model_floating_spherized.urdf"));
  return m;
}

inline const nlohmann::json& tasks() {
  static const nlohmann::json j = read_json(shared_dir() + "/benchmarks/mcvamp/whole_body_tasks.json");
  return j;
}

/// A Digit configuration from the 31-value layout (base xyz, quaternion xyzw, joints) to the model's.
inline std::vector<double> digit_configuration(const Model& m, const std::vector<double>& v) {
  const auto& names = tasks()["tasks"]["digit"]["configuration_layout"]["names"];
  std::vector<double> q(m.dof_count(), 0.0);
  const double n = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
  const double x = v[3] / n, y = v[4] / n, z = v[5] / n, w = v[6] / n;
  const double roll = std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  const double pitch = std::asin(std::clamp(2 * (w * y - z * x), -1.0, 1.0));
  const double yaw = std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
  const double base[6] = {v[0], v[1], v[2], roll, pitch, yaw};
  const char* suffix[6] = {"_x", "_y", "_z", "_roll", "_pitch", "_yaw"};
  for (int i = 0; i < 6; ++i) q[m.dof_index(std::string("floating_base") + suffix[i])] = base[i];
  for (std::size_t i = 7; i < names.size(); ++i) q[m.dof_index(names[i].get<std::string>())] = v[i];
  return q;
}

struct Problem {
  std::string name;
  std::shared_ptr<const ConstraintSet> set;
  std::vector<std::vector<double>> starts;    // near the manifold
  std::vector<std::vector<double>> manifold;  // starts projected tightly in double precision
};

inline std::array<double, 6> arr6(const nlohmann::json& j) { return {j[0], j[1], j[2], j[3], j[4], j[5]}; }

/// Projects the starts tightly (double precision) onto the manifold; keeps those that converge.
inline void make_manifold(Problem& p) {
  ProjectionSettings st;
  st.tolerance = 1e-9;
  st.max_iterations = 500;
  st.damping = 1e-8;
  st.rate = 1.0;
  for (auto q : p.starts)
    if (project_reference(*p.set, st, q)) p.manifold.push_back(q);
}

/// (a) The first plane problem of the sample, orientation free (the benchmark's default), or (e)
/// with the file's orientation bounds held (the ppo / keep-orientation suites' kind of TSR).
inline Problem plane(bool hold_orientation = false) {
  Problem p{hold_orientation ? "e_panda_plane_held" : "a_panda_plane", nullptr, {}, {}};
  auto set = std::make_shared<ConstraintSet>(panda());
  const auto sample = read_json(shared_dir() + "/benchmarks/mcvamp/plane_problems_sample.json");
  const auto& pr = sample[0];
  auto lo = arr6(pr["tsr_lower_bound"]), hi = arr6(pr["tsr_upper_bound"]);
  if (!hold_orientation)
    for (int i = 3; i < 6; ++i) lo[i] = -1000, hi[i] = 1000;
  set->add_task_space(hold_orientation ? "hand_on_plane_held" : "hand_on_plane", "panda_grasptarget",
                      pose7(pr["eef_transforms_ref_frame_w_world"]), pose7(pr["eef_transforms"]), lo, hi);
  p.set = set;
  for (int i = 0; i < 6; ++i) {
    if (sample[i]["eef_transforms"] != pr["eef_transforms"]) continue;
    p.starts.push_back(sample[i]["problem_start"]);
    p.starts.push_back(sample[i]["problem_end"]);
  }
  make_manifold(p);
  return p;
}

inline Problem line() {
  Problem p{"b_panda_line_fixed_orientation", nullptr, {}, {}};
  const auto& model = panda();
  // The line and orientation are read off a nominal pose: hand along world x, orientation fixed.
  const std::vector<double> nominal{0.0, 0.3, 0.0, -2.0, 0.0, 2.3, 0.785};
  KinematicsData<double> d(*model);
  forward_kinematics(*model, nominal.data(), d);
  const Transformd wTr = frame_pose(*model, d, model->frame_index("panda_grasptarget"));
  Transformd ref = wTr;  // keep the rotation, line through the nominal position
  auto set = std::make_shared<ConstraintSet>(model);
  // Position in the reference frame: only the reference x axis is free; rotation fixed (zero width).
  set->add_task_space("hand_on_line", "panda_grasptarget", Transformd::identity(), ref, {-10, 0, 0, 0, 0, 0}, {10, 0, 0, 0, 0, 0});
  p.set = set;
  p.starts.push_back(nominal);
  for (double s : {-0.4, -0.2, 0.2, 0.4}) {
    auto q = nominal;
    q[0] += s;
    q[3] += 0.5 * s;
    p.starts.push_back(q);
  }
  make_manifold(p);
  return p;
}

inline Problem bimanual() {
  Problem p{"c_iiwa_bimanual_relative_pose", nullptr, {}, {}};
  const auto& t = tasks()["tasks"]["bimanual_iiwa"];
  const auto& rc = t["relative_pose_constraint"];
  auto set = std::make_shared<ConstraintSet>(bimanual_iiwa());
  set->add_relative_pose("hold_object", "iiwa_right_iiwa_link_7", "iiwa_left_iiwa_link_7", pose7(rc["T_wxyz_xyz"]), arr6(rc["lower"]),
                         arr6(rc["upper"]));
  p.set = set;
  for (const char* k : {"top", "middle", "bottom"}) p.starts.push_back(t["seeds"]["configurations"][k]["values"]);
  make_manifold(p);
  return p;
}

/// Adds the Digit stack to `set` (feet, CoM, loops, optionally the box hold).
inline void add_digit_constraints(ConstraintSet& set, bool box_hold) {
  const auto& t = tasks()["tasks"]["digit"];
  const auto& feet = t["feet_tsr"];
  const char* foot_frames[2] = {"left_toe_roll", "right_toe_roll"};
  const char* foot_names[2] = {"left_foot", "right_foot"};
  for (int i = 0; i < 2; ++i)
    set.add_task_space(foot_names[i], foot_frames[i], pose7(feet["rTe_per_end_effector"][2 + i]),
                       pose7(feet["wTr_per_end_effector"][2 + i]), arr6(feet["lower_per_end_effector"][2 + i]),
                       arr6(feet["upper_per_end_effector"][2 + i]));
  std::vector<std::array<double, 2>> poly;
  for (const auto& v : t["com_constraint"]["polygon_ccw_xy"]) poly.push_back({v[0], v[1]});
  set.add_com_polygon("com_over_support", poly);
  for (const auto& loop : t["closed_loops"]["loops"]) {
    const double len = loop["length"];
    set.add_distance(loop["name"], loop["start_frame"], {0, 0, 0}, loop["end_frame"], {0, 0, 0}, len, len);
  }
  if (box_hold) {
    const auto& b = t["box_hold"];
    set.add_relative_pose("box_hold", "right_arm_eef", "left_arm_eef", pose7(b["T_wxyz_xyz"]), arr6(b["lower"]), arr6(b["upper"]));
  }
}

inline Problem digit_stack() {
  Problem p{"d_digit_whole_body", nullptr, {}, {}};
  const auto& model = digit();
  auto set = std::make_shared<ConstraintSet>(model);
  add_digit_constraints(*set, true);
  p.set = set;
  const auto& named = tasks()["tasks"]["digit"]["named_configurations"];
  for (const char* k : {"box_top_shelf_pickup", "rack_2"}) p.starts.push_back(digit_configuration(*model, named[k]["values"]));
  make_manifold(p);
  return p;
}

/// (f) The maze's TSR: hand height and roll/pitch held (+-1 cm, +-0.01 rad), x, y and yaw free;
/// manifold points from the first maze problems' start and goal.
inline Problem maze_tsr() {
  Problem p{"f_panda_maze_tsr", nullptr, {}, {}};
  auto set = std::make_shared<ConstraintSet>(panda());
  const auto scene = read_json(shared_dir() + "/benchmarks/mcvamp/maze_scene.json");
  const auto& t = scene["task_space_region"];
  const auto pose = [](const nlohmann::json& j) {
    const auto& q = j["orientation_wxyz"];
    const auto& x = j["position"];
    return from_quaternion_xyz({q[0], q[1], q[2], q[3]}, {x[0], x[1], x[2]});
  };
  set->add_task_space("maze_tsr", "panda_grasptarget", pose(t["eef_to_offset_rTe"]), pose(t["world_to_reference_wTr"]), arr6(t["lower"]),
                      arr6(t["upper"]));
  p.set = set;
  const auto problems = read_json(shared_dir() + "/benchmarks/mcvamp/maze_pen_problems.json");
  for (int i = 0; i < 4; ++i) {
    p.starts.push_back(problems[i]["problem_start"]);
    p.starts.push_back(problems[i]["problem_end"]);
  }
  make_manifold(p);
  return p;
}

/// Random seeds: every coordinate of a manifold point moved uniformly within +-radius, clamped to limits.
inline std::vector<std::vector<double>> seeds(const Problem& p, int count, double radius, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-radius, radius);
  std::vector<std::vector<double>> out;
  const auto& lo = p.set->lower_limits();
  const auto& hi = p.set->upper_limits();
  for (int i = 0; i < count; ++i) {
    auto q = p.manifold[i % p.manifold.size()];
    for (std::size_t j = 0; j < q.size(); ++j) q[j] = std::clamp(q[j] + u(rng), lo[j], hi[j]);
    out.push_back(q);
  }
  return out;
}

}  // namespace vcmp::problems
