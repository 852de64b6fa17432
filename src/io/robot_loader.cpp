#include "vcmp/io/robot_loader.hpp"

#include <tinyxml2.h>
#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#ifndef VCMP_SOURCE_ROBOT_DIR
#define VCMP_SOURCE_ROBOT_DIR ""
#endif
#ifndef VCMP_INSTALL_ROBOT_DIR
#define VCMP_INSTALL_ROBOT_DIR ""
#endif

namespace vcmp {
namespace {

std::string read_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read " + what + " file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

Transformd to_transform(const urdf::Pose& p) {
  std::array<double, 4> q{p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z};
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& v : q) v /= n;
  return from_quaternion_xyz(q, {p.position.x, p.position.y, p.position.z});
}

struct JointInfo {
  std::string name, type;
  int line = 0;
};

// Structural pre-check with tinyxml2 so that errors name the file, element and line.
std::vector<JointInfo> scan_urdf(const std::string& xml, const std::string& source) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw Error(source + ": malformed XML at line " + std::to_string(doc.ErrorLineNum()) + ": " + doc.ErrorStr());
  const auto* robot = doc.FirstChildElement("robot");
  if (!robot) throw Error(source + ": no <robot> element");
  std::vector<JointInfo> joints;
  for (const auto* j = robot->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
    const char* name = j->Attribute("name");
    const char* type = j->Attribute("type");
    JointInfo info{name ? name : "", type ? type : "", j->GetLineNum()};
    if (info.name.empty()) throw Error(source + ": <joint> at line " + std::to_string(info.line) + " has no name");
    static const std::set<std::string> known{"revolute", "continuous", "prismatic", "fixed", "floating"};
    if (!known.count(info.type))
      throw Error(source + ": joint '" + info.name + "' (line " + std::to_string(info.line) + ") has unsupported type '" + info.type +
                  "' (supported: revolute, continuous, prismatic, fixed, floating)");
    for (const char* tag : {"parent", "child"}) {
      const auto* e = j->FirstChildElement(tag);
      if (!e || !e->Attribute("link"))
        throw Error(source + ": joint '" + info.name + "' (line " + std::to_string(info.line) + ") has no <" + tag + " link=...>");
    }
    joints.push_back(info);
  }
  return joints;
}

class Builder {
 public:
  Builder(const urdf::ModelInterface& urdf, const std::vector<JointInfo>& order, std::string source)
      : urdf_(urdf), source_(std::move(source)) {
    for (const auto& j : order) {
      const auto& joint = urdf_.joints_.at(j.name);
      if (joint->type == urdf::Joint::FIXED || joint->mimic) continue;
      dof_of_[j.name] = static_cast<int>(model_.dofs.size());
      if (joint->type == urdf::Joint::FLOATING) {
        model_.floating_base = true;
        for (const char* s : {"_x", "_y", "_z"}) model_.dofs.push_back({j.name + s, -10, 10, 0, false});
        for (const char* s : {"_roll", "_pitch", "_yaw"})
          model_.dofs.push_back({j.name + s, -std::numbers::pi, std::numbers::pi, 0, false});
      } else if (joint->type == urdf::Joint::CONTINUOUS) {
        model_.dofs.push_back({j.name, -std::numbers::pi, std::numbers::pi, joint->limits ? joint->limits->velocity : 0, false});
      } else {
        if (!joint->limits) throw Error(source_ + ": joint '" + j.name + "' has no <limit>");
        const auto& l = *joint->limits;
        if (!(l.lower <= l.upper))
          throw Error(source_ + ": joint '" + j.name + "' has lower limit " + std::to_string(l.lower) + " above upper " +
                      std::to_string(l.upper));
        model_.dofs.push_back({j.name, l.lower, l.upper, l.velocity, true});
      }
    }
  }

  Model build() {
    model_.name = urdf_.getName();
    model_.source = source_;
    const auto root = urdf_.getRoot();
    if (!root) throw Error(source_ + ": no root link");
    model_.bodies.push_back(Body{root->name, "", -1, JointType::Root, Transformd::identity(), -1, 1, 0, 0, {0, 0, 0}, {}, 0});
    visit(*root, 0, Transformd::identity());
    model_.finalize();
    return std::move(model_);
  }

 private:
  // Adds a body moving along/about `axis` of the frame (parent, offset * origin); returns the
  // child link's offset from the new body.
  std::pair<int, Transformd> add_moving(int parent, const Transformd& joint_frame, Vec3d axis, JointType type, const std::string& link,
                                        const std::string& joint, int dof, double mult, double off) {
    const double n = std::sqrt(dot(axis, axis));
    if (!(n > 1e-12)) throw Error(source_ + ": joint '" + joint + "' has a zero axis");
    axis = (1.0 / n) * axis;
    const Transformd align = align_z_to(axis);
    Body b{link, joint, parent, type, compose(joint_frame, align), dof, mult, off, 0, {0, 0, 0}, {}, 0};
    model_.bodies.push_back(b);
    return {model_.body_count() - 1, inverse(align)};
  }

  void visit(const urdf::Link& link, int body, const Transformd& offset) {
    model_.frames.push_back({link.name, body, offset});
    if (link.inertial && link.inertial->mass > 0) {
      Body& b = model_.bodies[body];
      const Vec3d c = apply(compose(offset, to_transform(link.inertial->origin)), Vec3d{0, 0, 0});
      const double m = link.inertial->mass;
      b.com = (1.0 / (b.mass + m)) * (Vec3d{b.mass * b.com.x, b.mass * b.com.y, b.mass * b.com.z} + m * c);
      b.mass += m;
    }
    add_spheres(link, body, offset);
    std::vector<urdf::JointSharedPtr> mine(link.child_joints.begin(), link.child_joints.end());
    for (const auto& joint : mine) {
      const auto child = urdf_.getLink(joint->child_link_name);
      model_.adjacent_links.emplace_back(link.name, child->name);
      const Transformd frame = compose(offset, to_transform(joint->parent_to_joint_origin_transform));
      const Vec3d axis{joint->axis.x, joint->axis.y, joint->axis.z};
      int dof = -1;
      double mult = 1, off = 0;
      if (joint->mimic && joint->type != urdf::Joint::FIXED) {
        const auto it = dof_of_.find(joint->mimic->joint_name);
        if (it == dof_of_.end())
          throw Error(source_ + ": joint '" + joint->name + "' mimics '" + joint->mimic->joint_name + "', which is not a moving joint");
        dof = it->second;
        mult = joint->mimic->multiplier;
        off = joint->mimic->offset;
      } else if (joint->type != urdf::Joint::FIXED) {
        dof = dof_of_.at(joint->name);
      }
      switch (joint->type) {
        case urdf::Joint::FIXED:
          visit(*child, body, frame);
          break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS: {
          auto [b, o] = add_moving(body, frame, axis, JointType::Revolute, child->name, joint->name, dof, mult, off);
          visit(*child, b, o);
          break;
        }
        case urdf::Joint::PRISMATIC: {
          auto [b, o] = add_moving(body, frame, axis, JointType::Prismatic, child->name, joint->name, dof, mult, off);
          visit(*child, b, o);
          break;
        }
        case urdf::Joint::FLOATING: {
          if (joint->mimic) throw Error(source_ + ": floating joint '" + joint->name + "' cannot mimic");
          // x, y, z translations, then yaw (z), pitch (y), roll (x): R = Rz Ry Rx.
          int b = body;
          Transformd o = frame;
          const Vec3d axes[6] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 1}, {0, 1, 0}, {1, 0, 0}};
          const int dofs[6] = {0, 1, 2, 5, 4, 3};
          for (int k = 0; k < 6; ++k) {
            const bool last = k == 5;
            const std::string name = last ? child->name : joint->name + "/" + model_.dofs[dof + dofs[k]].name;
            std::tie(b, o) = add_moving(b, o, axes[k], k < 3 ? JointType::Prismatic : JointType::Revolute, name,
                                        model_.dofs[dof + dofs[k]].name, dof + dofs[k], 1, 0);
          }
          visit(*child, b, o);
          break;
        }
        default:
          throw Error(source_ + ": joint '" + joint->name + "' has an unsupported type");
      }
    }
  }

  void add_spheres(const urdf::Link& link, int body, const Transformd& offset) {
    int index = -1;
    for (const auto& c : link.collision_array) {
      if (!c || !c->geometry) continue;
      if (c->geometry->type != urdf::Geometry::SPHERE) {
        static const char* names[] = {"sphere", "box", "cylinder", "mesh"};
        const int t = static_cast<int>(c->geometry->type);
        const std::string w = source_ + ": link '" + link.name + "': " + (t >= 0 && t < 4 ? names[t] : "unknown") +
                              " collision geometry ignored (only spheres are used)";
        model_.warnings.push_back(w);
        continue;
      }
      const double r = static_cast<const urdf::Sphere&>(*c->geometry).radius;
      if (!(r > 0) || !std::isfinite(r)) throw Error(source_ + ": link '" + link.name + "' has a sphere of radius " + std::to_string(r));
      if (index < 0) {
        index = static_cast<int>(model_.collision_links.size());
        const int s = model_.sphere_count();
        model_.collision_links.push_back({link.name, body, s, s});
      }
      const Vec3d centre = apply(compose(offset, to_transform(c->origin)), Vec3d{0, 0, 0});
      model_.spheres.push_back({body, centre, r, index});
      model_.collision_links[index].sphere_end = model_.sphere_count();
    }
  }

  const urdf::ModelInterface& urdf_;
  std::string source_;
  Model model_;
  std::map<std::string, int> dof_of_;
};

struct Builtin {
  const char* name;
  const char* urdf;
  const char* srdf;
};
constexpr Builtin kBuiltins[] = {
    {"panda", "panda/panda.urdf", "panda/panda.srdf"},
    {"iiwa14", "iiwa14/iiwa14.urdf", "iiwa14/iiwa14.srdf"},
    {"bimanual_iiwa14", "bimanual_iiwa14/bimanual_iiwa14.urdf", "bimanual_iiwa14/bimanual_iiwa14.srdf"},
};

}  // namespace

Model load_urdf_string(const std::string& xml, const std::string& source) {
  const auto order = scan_urdf(xml, source);
  std::ostringstream captured;
  auto* old = std::cerr.rdbuf(captured.rdbuf());
  urdf::ModelInterfaceSharedPtr urdf;
  try {
    urdf = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    std::cerr.rdbuf(old);
    throw Error(source + ": invalid URDF: " + e.what());
  }
  std::cerr.rdbuf(old);
  if (!urdf) throw Error(source + ": invalid URDF (urdfdom rejected it; check links, joints, limits and origins)");
  return Builder(*urdf, order, source).build();
}

Model load_urdf(const std::string& urdf_path, const std::string& srdf_path) {
  Model m = load_urdf_string(read_file(urdf_path, "URDF"), urdf_path);
  if (!srdf_path.empty()) apply_srdf(m, srdf_path);
  return m;
}

void apply_srdf(Model& model, const std::string& srdf_path) {
  const std::string xml = read_file(srdf_path, "SRDF");
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.c_str(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw Error(srdf_path + ": malformed XML at line " + std::to_string(doc.ErrorLineNum()) + ": " + doc.ErrorStr());
  const auto* robot = doc.FirstChildElement("robot");
  if (!robot) throw Error(srdf_path + ": no <robot> element");
  for (const auto* e = robot->FirstChildElement("disable_collisions"); e; e = e->NextSiblingElement("disable_collisions")) {
    const char* a = e->Attribute("link1");
    const char* b = e->Attribute("link2");
    const std::string where = srdf_path + ": <disable_collisions> at line " + std::to_string(e->GetLineNum());
    if (!a || !b) throw Error(where + " needs link1 and link2");
    for (const char* l : {a, b})
      if (!model.has_frame(l)) throw Error(where + " names link '" + std::string(l) + "', which robot '" + model.name + "' does not have");
    model.disabled_links.emplace_back(a, b);
  }
  model.finalize();
}

std::vector<std::string> builtin_robots() {
  std::vector<std::string> names;
  for (const auto& b : kBuiltins) names.emplace_back(b.name);
  return names;
}

std::string robot_directory() {
  if (const char* env = std::getenv("VCMP_ROBOT_DIR"); env && *env) return env;
  for (const char* dir : {VCMP_SOURCE_ROBOT_DIR, VCMP_INSTALL_ROBOT_DIR})
    if (*dir && std::filesystem::is_directory(dir)) return dir;
  throw Error("cannot find the built-in robot directory (set VCMP_ROBOT_DIR)");
}

Model load_robot(const std::string& spec, const std::string& srdf_path) {
  for (const auto& b : kBuiltins) {
    if (spec != b.name) continue;
    const std::string dir = robot_directory() + "/";
    Model m = load_urdf(dir + b.urdf, srdf_path.empty() ? dir + b.srdf : srdf_path);
    m.name = b.name;
    return m;
  }
  if (std::filesystem::exists(spec)) return load_urdf(spec, srdf_path);
  std::string names;
  for (const auto& b : kBuiltins) names += std::string(names.empty() ? "" : ", ") + b.name;
  throw Error("unknown robot '" + spec + "': not a built-in robot (" + names + ") and no such URDF file");
}

}  // namespace vcmp
