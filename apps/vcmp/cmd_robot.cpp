// `vcmp fk` and `vcmp robot-info`.
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace vcmp::cli {
namespace {

using json = nlohmann::json;

json pose_json(const Transformd& t) {
  const auto q = to_quaternion(t);
  return {{"position", {t.p[0], t.p[1], t.p[2]}}, {"quaternion_wxyz", {q[0], q[1], q[2], q[3]}}};
}

struct RobotOptions {
  std::string robot = "panda", srdf;
  void add(CLI::App& app) {
    app.add_option("--robot", robot, "Built-in robot name or URDF path")->capture_default_str();
    app.add_option("--srdf", srdf, "SRDF path (with a URDF)");
  }
};

const Register fk{{"fk", "Forward kinematics: frame poses (position, wxyz quaternion) and centre of mass as JSON",
                   [](CLI::App& app) -> std::function<int()> {
                     auto robot = std::make_shared<RobotOptions>();
                     auto q = std::make_shared<std::string>();
                     auto frames = std::make_shared<std::vector<std::string>>();
                     robot->add(app);
                     app.add_option("--q", *q, "Configuration q1,q2,... (rad, m)")->required();
                     app.add_option("--frame", *frames, "Frames to print (default: all)");
                     return [=] {
                       const Model m = load_robot(robot->robot, robot->srdf);
                       const std::vector<double> qv = parse_vector(*q, "--q");
                       m.check_configuration(qv, "--q");
                       std::vector<std::string> names = *frames;
                       if (names.empty())
                         for (const auto& f : m.frames) names.push_back(f.name);
                       std::vector<int> idx;
                       for (const auto& f : names) idx.push_back(m.frame_index(f));
                       KinematicsData<double> d(m);
                       forward_kinematics(m, qv.data(), d);
                       json jf = json::object();
                       for (std::size_t i = 0; i < names.size(); ++i) jf[names[i]] = pose_json(frame_pose(m, d, idx[i]));
                       const auto c = centre_of_mass(m, d);
                       json out{{"robot", m.name}, {"q", qv}, {"frames", jf}, {"centre_of_mass", {c.x, c.y, c.z}}, {"mass", m.total_mass}};
                       std::cout << out.dump(2) << "\n";
                       return 0;
                     };
                   }}};

const Register info{
    {"robot-info", "Joints, limits, frames and sphere counts as JSON", [](CLI::App& app) -> std::function<int()> {
       auto robot = std::make_shared<RobotOptions>();
       robot->add(app);
       return [=] {
         const Model m = load_robot(robot->robot, robot->srdf);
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
       };
     }}};

}  // namespace
}  // namespace vcmp::cli
