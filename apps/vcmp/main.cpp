// vcmp command-line tool: thin front end over the library.
#include <CLI/CLI.hpp>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace {

using json = nlohmann::json;

std::vector<double> parse_vector(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || item.find_first_not_of(" \t", used) != std::string::npos)
      throw vcmp::Error(what + "[" + std::to_string(out.size()) + "] = '" + item + "' is not a number");
    out.push_back(v);
  }
  return out;
}

json pose_json(const vcmp::Transformd& t) {
  const auto q = vcmp::to_quaternion(t);
  return {{"position", {t.p[0], t.p[1], t.p[2]}}, {"quaternion_wxyz", {q[0], q[1], q[2], q[3]}}};
}

int run_fk(const std::string& robot, const std::string& srdf, const std::string& q_text, std::vector<std::string> frames) {
  const vcmp::Model m = vcmp::load_robot(robot, srdf);
  const std::vector<double> q = parse_vector(q_text, "--q");
  m.check_configuration(q, "--q");
  if (frames.empty())
    for (const auto& f : m.frames) frames.push_back(f.name);
  vcmp::KinematicsData<double> d(m);
  vcmp::forward_kinematics(m, q.data(), d);
  json out{{"robot", m.name}, {"q", q}};
  json jf = json::object();
  for (const auto& f : frames) jf[f] = pose_json(vcmp::frame_pose(m, d, m.frame_index(f)));
  out["frames"] = jf;
  const auto c = vcmp::centre_of_mass(m, d);
  out["centre_of_mass"] = {c.x, c.y, c.z};
  out["mass"] = m.total_mass;
  std::cout << out.dump(2) << "\n";
  return 0;
}

int run_robot_info(const std::string& robot, const std::string& srdf) {
  const vcmp::Model m = vcmp::load_robot(robot, srdf);
  json joints = json::array();
  for (const auto& d : m.dofs) joints.push_back({{"name", d.name}, {"lower", d.lower}, {"upper", d.upper}, {"bounded", d.bounded}});
  json links = json::array();
  for (const auto& l : m.collision_links)
    links.push_back({{"link", l.name}, {"spheres", l.sphere_end - l.sphere_begin}, {"bounding_radius", l.bound_radius}});
  json frames = json::array();
  for (const auto& f : m.frames) frames.push_back(f.name);
  json out{{"robot", m.name},
           {"source", m.source},
           {"dof", m.dof_count()},
           {"floating_base", m.floating_base},
           {"mass", m.total_mass},
           {"joints", joints},
           {"frames", frames},
           {"collision_links", links},
           {"spheres", m.sphere_count()},
           {"self_collision_pairs", m.self_pairs.size()},
           {"warnings", m.warnings}};
  std::cout << out.dump(2) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"vcmp: vectorized constrained motion planning"};
  app.require_subcommand(1);
  std::string robot = "panda", srdf, q;
  std::vector<std::string> frames;

  auto* fk = app.add_subcommand("fk", "Forward kinematics: frame poses and centre of mass as JSON");
  fk->add_option("--robot", robot, "Built-in robot name or URDF path")->capture_default_str();
  fk->add_option("--srdf", srdf, "SRDF path (with a URDF)");
  fk->add_option("--q", q, "Configuration q1,q2,... (rad, m)")->required();
  fk->add_option("--frame", frames, "Frames to print (default: all)");

  auto* info = app.add_subcommand("robot-info", "Joints, limits, frames and sphere counts as JSON");
  info->add_option("--robot", robot, "Built-in robot name or URDF path")->capture_default_str();
  info->add_option("--srdf", srdf, "SRDF path (with a URDF)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    if (*fk) return run_fk(robot, srdf, q, frames);
    if (*info) return run_robot_info(robot, srdf);
  } catch (const vcmp::Error& e) {
    std::cerr << "vcmp: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "vcmp: error: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
