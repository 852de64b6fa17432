// Shared helpers for the robot reference tests: the robots under test, random configurations,
// batched evaluation at a lane width, and an independent URDF reading with tinyxml2.
#pragma once

#include <tinyxml2.h>

#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace vcmp::test {

inline std::string shared(const std::string& rel) { return std::string(VCMP_SHARED_DIR) + "/" + rel; }
inline std::string source(const std::string& rel) { return std::string(VCMP_SOURCE_DIR) + "/" + rel; }

inline std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A robot under test: its URDF text (as our loader and the references see it) and our model.
struct Robot {
  std::string name;
  std::string urdf;  // text given to KDL / DART
  Model model;
  bool floating = false;
  std::string base_link;  // for floating bases: the link the floating joint carries
};

/// G1's URDF ships without its floating joint (commented out); this adds it, as the file suggests.
inline std::string with_floating_root(const std::string& urdf, const std::string& root) {
  const std::string joint =
      "<link name=\"world\"/><joint name=\"floating_base_joint\" type=\"floating\"><parent link=\"world\"/>"
      "<child link=\"" +
      root + "\"/></joint>";
  const auto at = urdf.find('>', urdf.find("<robot")) + 1;
  return urdf.substr(0, at) + joint + urdf.substr(at);
}

/// A chain whose joint origins turn by every one of the 24 rotations that permute the axes with
/// signs (rpy in multiples of pi / 2), on revolute, fixed and prismatic joints in turn, each
/// link with a collision sphere: every signed-permutation path of the kinematics.
inline std::string permuted_chain_urdf() {
  static const int rpy[24][3] = {{0, 0, 0},   {0, 2, 2},   {0, 2, 0},  {0, 0, 2},  {-1, 2, 2},  {-1, 0, 0},   {-1, 2, 0},  {-1, 0, 2},
                                 {0, 2, -1},  {0, 0, 1},   {0, 0, -1}, {0, 2, 1},  {-1, 2, -1}, {-1, 0, 1},   {-1, 2, 1},  {-1, 0, -1},
                                 {-1, -1, 0}, {-1, -1, 2}, {-1, 1, 2}, {-1, 1, 0}, {-1, -1, 1}, {-1, -1, -1}, {-1, 1, -1}, {-1, 1, 1}};
  static const char* types[4] = {"revolute", "revolute", "fixed", "prismatic"};
  std::ostringstream u;
  u.precision(17);
  const double h = 1.5707963267948966;
  u << "<robot name=\"permuted_chain\"><link name=\"l0\"/>";
  for (int i = 0; i < 24; ++i) {
    const std::string type = types[i % 4];
    u << "<link name=\"l" << i + 1
      << "\"><collision><origin xyz=\"0.01 -0.02 0.03\"/><geometry><sphere radius=\"0.02\"/></geometry></collision></link>"
      << "<joint name=\"j" << i + 1 << "\" type=\"" << type << "\"><parent link=\"l" << i << "\"/><child link=\"l" << i + 1 << "\"/>"
      << "<origin xyz=\"" << 0.01 * (i % 3) << " " << -0.02 * (i % 2) << " 0.05\" rpy=\"" << rpy[i][0] * h << " " << rpy[i][1] * h << " "
      << rpy[i][2] * h << "\"/>";
    if (type != "fixed") u << "<axis xyz=\"0 0 1\"/><limit lower=\"-2.5\" upper=\"2.5\" effort=\"1\" velocity=\"1\"/>";
    u << "</joint>";
  }
  u << "</robot>";
  return u.str();
}

inline Robot make_robot(const std::string& name) {
  auto from_file = [&](const std::string& path, const std::string& srdf) {
    Model m = load_urdf(path, srdf);
    return Robot{name, read_text(path), std::move(m)};
  };
  Robot r;
  if (name == "panda" || name == "iiwa14") {
    r = from_file(source("robots/" + name + "/" + name + ".urdf"), source("robots/" + name + "/" + name + ".srdf"));
  } else if (name == "shared_panda") {
    r = from_file(shared("robots/panda/panda_spherized.urdf"), shared("robots/panda/panda.srdf"));
  } else if (name == "shared_iiwa14") {
    r = from_file(shared("robots/iiwa14/iiwa14_spheres_collision.urdf"), "");
  } else if (name == "digit") {
    r = from_file(shared("robots/digit/digit_model_floating_spherized.urdf"), "");
    r.base_link = "torso";
  } else if (name == "g1_fixed") {
    r = from_file(shared("robots/g1/g1_29dof.urdf"), "");
  } else if (name == "g1") {
    r.urdf = with_floating_root(read_text(shared("robots/g1/g1_29dof.urdf")), "pelvis");
    r.model = load_urdf_string(r.urdf, "g1_29dof.urdf + floating_base_joint");
    r.base_link = "pelvis";
  } else if (name == "permuted_chain") {
    r.urdf = permuted_chain_urdf();
    r.model = load_urdf_string(r.urdf, "permuted_chain (test)");
  }
  r.name = name;
  r.floating = r.model.floating_base;
  return r;
}

inline const std::vector<std::string>& robot_names() {
  static const std::vector<std::string> names{"panda", "iiwa14", "shared_panda", "shared_iiwa14", "digit", "g1_fixed", "g1"};
  return names;
}

/// n random configurations within the coordinate limits (floating base: +-10 m, +-pi).
inline std::vector<std::vector<double>> random_configurations(const Model& m, int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::vector<double>> out(n, std::vector<double>(m.dof_count()));
  for (auto& q : out)
    for (int j = 0; j < m.dof_count(); ++j) q[j] = std::uniform_real_distribution<double>(m.dofs[j].lower, m.dofs[j].upper)(rng);
  return out;
}

/// Packs configurations [first, first + width) into lanes (repeating the last one past the end).
template <class V>
std::vector<V> pack(const std::vector<std::vector<double>>& qs, std::size_t first) {
  const std::size_t nd = qs[0].size();
  std::vector<V> q(nd);
  for (std::size_t j = 0; j < nd; ++j) {
    simd::Scalar<V> buf[simd::width<V> > 0 ? simd::width<V> : 1];
    for (int l = 0; l < simd::width<V>; ++l) buf[l] = static_cast<simd::Scalar<V>>(qs[std::min(first + l, qs.size() - 1)][j]);
    q[j] = simd::load<V>(buf);
  }
  return q;
}

/// Pose of lane `l` as doubles.
template <class V>
Transformd lane_pose(const Transform<V>& t, int l) {
  Transformd o;
  for (int i = 0; i < 9; ++i) o.r[i] = simd::lane(t.r[i], l);
  for (int i = 0; i < 3; ++i) o.p[i] = simd::lane(t.p[i], l);
  return o;
}

/// Largest position difference and rotation angle (small-angle: |vee(Ra^T Rb - Rb^T Ra)| / 2) between poses.
inline std::pair<double, double> pose_error(const Transformd& a, const Transformd& b) {
  double dp = 0;
  for (int i = 0; i < 3; ++i) dp = std::max(dp, std::abs(a.p[i] - b.p[i]));
  double m[9];  // a^T b
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m[3 * i + j] = a.r[i] * b.r[j] + a.r[3 + i] * b.r[3 + j] + a.r[6 + i] * b.r[6 + j];
  const double wx = (m[7] - m[5]) / 2, wy = (m[2] - m[6]) / 2, wz = (m[3] - m[1]) / 2;
  double angle = std::sqrt(wx * wx + wy * wy + wz * wz);
  if (m[0] + m[4] + m[8] < 1) angle = 3.0;  // rotations more than 90 degrees apart
  return {dp, angle};
}

/// A URDF sphere as written in the file (link frame), read independently of our loader.
struct UrdfSphere {
  std::string link;
  double xyz[3];
  double radius;
};

inline std::vector<UrdfSphere> urdf_spheres(const std::string& xml) {
  tinyxml2::XMLDocument doc;
  doc.Parse(xml.c_str());
  std::vector<UrdfSphere> out;
  for (auto* l = doc.RootElement()->FirstChildElement("link"); l; l = l->NextSiblingElement("link"))
    for (auto* c = l->FirstChildElement("collision"); c; c = c->NextSiblingElement("collision")) {
      const auto* s = c->FirstChildElement("geometry") ? c->FirstChildElement("geometry")->FirstChildElement("sphere") : nullptr;
      if (!s) continue;
      UrdfSphere u{l->Attribute("name"), {0, 0, 0}, s->DoubleAttribute("radius")};
      if (const auto* o = c->FirstChildElement("origin"); o && o->Attribute("xyz")) {
        std::istringstream ss(o->Attribute("xyz"));
        ss >> u.xyz[0] >> u.xyz[1] >> u.xyz[2];
      }
      out.push_back(u);
    }
  return out;
}

/// The URDF without visual and collision geometry (the references need no meshes).
inline std::string without_geometry(const std::string& xml) {
  tinyxml2::XMLDocument doc;
  doc.Parse(xml.c_str());
  for (auto* l = doc.RootElement()->FirstChildElement("link"); l; l = l->NextSiblingElement("link")) {
    while (auto* v = l->FirstChildElement("visual")) l->DeleteChild(v);
    while (auto* c = l->FirstChildElement("collision")) l->DeleteChild(c);
  }
  tinyxml2::XMLPrinter p;
  doc.Print(&p);
  return p.CStr();
}

}  // namespace vcmp::test
