// Robot loading: bad input gives a vcmp::Error naming the file / element / index, and the CLI
// exits with status 2; good input (built-ins, continuous and mimic joints) loads correctly.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace vcmp {
namespace {

namespace fs = std::filesystem;

class RobotLoading : public ::testing::Test {
 protected:
  fs::path dir;
  void SetUp() override {
    dir = fs::temp_directory_path() / ("vcmp_robot_loading_" + std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir / name;
    std::ofstream(p) << text;
    return p.string();
  }

  /// Runs the CLI; returns its exit status, stdout in `out`, stderr in `err`.
  int cli(const std::string& args, std::string* out = nullptr, std::string* err = nullptr) {
    const std::string o = (dir / "out.txt").string(), e = (dir / "err.txt").string();
    const int rc = std::system((std::string(VCMP_CLI) + " " + args + " > " + o + " 2> " + e).c_str());
    auto slurp = [](const std::string& p) {
      std::ifstream in(p);
      std::stringstream ss;
      ss << in.rdbuf();
      return ss.str();
    };
    if (out) *out = slurp(o);
    if (err) *err = slurp(e);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  }
};

// Two links and a revolute joint, with a placeholder for extra joints and links.
std::string tiny_urdf(const std::string& extra = "", const std::string& joint_type = "revolute") {
  return "<robot name=\"tiny\">\n"
         "  <link name=\"base\"/>\n"
         "  <link name=\"arm\"><inertial><origin xyz=\"0.5 0 0\"/><mass value=\"2\"/>"
         "<inertia ixx=\"1\" iyy=\"1\" izz=\"1\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>"
         "<collision><origin xyz=\"0.5 0 0\"/><geometry><sphere radius=\"0.1\"/></geometry></collision></link>\n"
         "  <joint name=\"shoulder\" type=\"" +
         joint_type +
         "\"><parent link=\"base\"/><child link=\"arm\"/><axis xyz=\"0 0 1\"/>"
         "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n" +
         extra + "</robot>\n";
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not a vcmp::Error: ") + e.what();
  }
  return "no error";
}

TEST_F(RobotLoading, MissingUrdfNamesTheFile) {
  const std::string path = (dir / "nope.urdf").string();
  const std::string msg = error_of([&] { load_urdf(path); });
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
  EXPECT_EQ(cli("fk --robot " + path + " --q 0"), 2);
  EXPECT_NE(error_of([] { load_robot("no_such_robot"); }).find("no_such_robot"), std::string::npos);
  EXPECT_EQ(cli("robot-info --robot no_such_robot"), 2);
}

TEST_F(RobotLoading, MissingSrdfNamesTheFile) {
  const std::string urdf = write("tiny.urdf", tiny_urdf());
  const std::string srdf = (dir / "nope.srdf").string();
  const std::string msg = error_of([&] { load_urdf(urdf, srdf); });
  EXPECT_NE(msg.find(srdf), std::string::npos) << msg;
  EXPECT_EQ(cli("robot-info --robot " + urdf + " --srdf " + srdf), 2);
}

TEST_F(RobotLoading, MalformedXmlNamesFileAndLine) {
  const std::string urdf = write("bad.urdf", "<robot name=\"x\">\n  <link name=\"a\">\n</robot>\n");
  const std::string msg = error_of([&] { load_urdf(urdf); });
  EXPECT_NE(msg.find(urdf), std::string::npos) << msg;
  EXPECT_NE(msg.find("line"), std::string::npos) << msg;
  std::string err;
  EXPECT_EQ(cli("robot-info --robot " + urdf, nullptr, &err), 2);
  EXPECT_NE(err.find("bad.urdf"), std::string::npos) << err;

  const std::string good = write("tiny.urdf", tiny_urdf());
  const std::string srdf = write("bad.srdf", "<robot name=\"tiny\"><disable_collisions link1=\"base\"</robot>");
  const std::string smsg = error_of([&] { load_urdf(good, srdf); });
  EXPECT_NE(smsg.find(srdf), std::string::npos) << smsg;
  EXPECT_EQ(cli("robot-info --robot " + good + " --srdf " + srdf), 2);
}

TEST_F(RobotLoading, UnknownJointTypeNamesTheJoint) {
  const std::string urdf = write("planar.urdf", tiny_urdf("", "planar"));
  const std::string msg = error_of([&] { load_urdf(urdf); });
  EXPECT_NE(msg.find("shoulder"), std::string::npos) << msg;
  EXPECT_NE(msg.find("planar"), std::string::npos) << msg;
  EXPECT_NE(msg.find(urdf), std::string::npos) << msg;
  EXPECT_EQ(cli("fk --robot " + urdf + " --q 0"), 2);
}

TEST_F(RobotLoading, SrdfWithUnknownLinkNamesLinkAndFile) {
  const std::string urdf = write("tiny.urdf", tiny_urdf());
  const std::string srdf =
      write("tiny.srdf", "<robot name=\"tiny\">\n<disable_collisions link1=\"base\" link2=\"elbow\" reason=\"Never\"/>\n</robot>");
  const std::string msg = error_of([&] { load_urdf(urdf, srdf); });
  EXPECT_NE(msg.find("elbow"), std::string::npos) << msg;
  EXPECT_NE(msg.find(srdf), std::string::npos) << msg;
  EXPECT_NE(msg.find("line 2"), std::string::npos) << msg;
  EXPECT_EQ(cli("robot-info --robot " + urdf + " --srdf " + srdf), 2);
}

TEST_F(RobotLoading, UnknownFrameIsNamed) {
  const Model m = load_robot("panda");
  EXPECT_NE(error_of([&] { m.frame_index("panda_link99"); }).find("panda_link99"), std::string::npos);
  std::string err;
  EXPECT_EQ(cli("fk --robot panda --q 0,0,0,0,0,0,0 --frame panda_link99", nullptr, &err), 2);
  EXPECT_NE(err.find("panda_link99"), std::string::npos) << err;
}

TEST_F(RobotLoading, BadConfigurationNamesTheIndex) {
  const Model m = load_robot("panda");
  const std::vector<double> short_q(6, 0.0);
  EXPECT_NE(error_of([&] { m.check_configuration(short_q); }).find("6 values"), std::string::npos);
  std::vector<double> q(7, 0.0);
  q[3] = std::numeric_limits<double>::quiet_NaN();
  const std::string msg = error_of([&] { m.check_configuration(q); });
  EXPECT_NE(msg.find("[3]"), std::string::npos) << msg;
  q[3] = std::numeric_limits<double>::infinity();
  EXPECT_NE(error_of([&] { m.check_configuration(q); }).find("[3]"), std::string::npos);
  std::string err;
  EXPECT_EQ(cli("fk --robot panda --q 0,0,0", nullptr, &err), 2);
  EXPECT_NE(err.find("3 values"), std::string::npos) << err;
  EXPECT_EQ(cli("fk --robot panda --q 0,0,0,nan,0,0,0", nullptr, &err), 2);
  EXPECT_NE(err.find("[3]"), std::string::npos) << err;
  EXPECT_EQ(cli("fk --robot panda --q 0,0,x,0,0,0,0", nullptr, &err), 2);
  EXPECT_NE(err.find("[2]"), std::string::npos) << err;
}

TEST_F(RobotLoading, NonSphereGeometryIsIgnoredWithAWarningNamingTheLink) {
  const Model m = load_urdf(std::string(VCMP_SHARED_DIR) + "/robots/iiwa14/iiwa14_spheres_collision.urdf");
  ASSERT_FALSE(m.warnings.empty());
  EXPECT_NE(m.warnings[0].find("iiwa_link_0"), std::string::npos) << m.warnings[0];
  EXPECT_NE(m.warnings[0].find("cylinder"), std::string::npos) << m.warnings[0];
  EXPECT_EQ(m.collision_link_index("iiwa_link_0"), -1);
}

TEST_F(RobotLoading, ContinuousAndMimicJoints) {
  const std::string extra =
      "  <link name=\"hand\"/>\n"
      "  <joint name=\"wrist\" type=\"continuous\"><parent link=\"arm\"/><child link=\"hand\"/><origin xyz=\"1 0 0\"/>"
      "<axis xyz=\"0 0 1\"/></joint>\n"
      "  <link name=\"finger\"/>\n"
      "  <joint name=\"finger_joint\" type=\"revolute\"><parent link=\"hand\"/><child link=\"finger\"/><origin xyz=\"0.1 0 0\"/>"
      "<axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/>"
      "<mimic joint=\"shoulder\" multiplier=\"2\" offset=\"0.1\"/></joint>\n";
  const Model m = load_urdf_string(tiny_urdf(extra), "tiny+mimic");
  ASSERT_EQ(m.dof_count(), 2);  // shoulder, wrist; the mimic joint adds no coordinate
  EXPECT_FALSE(m.dofs[1].bounded);
  KinematicsData<double> d(m);
  const double q[2] = {0.3, 0.5};
  forward_kinematics(m, q, d);
  const Transformd f = frame_pose(m, d, m.frame_index("finger"));
  // Planar chain about z: finger angle = shoulder + wrist + (2 * shoulder + 0.1).
  const double angle = 0.3 + 0.5 + 2 * 0.3 + 0.1;
  EXPECT_NEAR(std::atan2(f.r[3], f.r[0]), angle, 1e-12);
  EXPECT_NEAR(f.p[0], std::cos(0.3) + 0.1 * std::cos(0.8), 1e-12);
  EXPECT_NEAR(f.p[1], std::sin(0.3) + 0.1 * std::sin(0.8), 1e-12);
}

TEST_F(RobotLoading, CliFkGivesThePandaFlangeAtZero) {
  std::string out;
  ASSERT_EQ(cli("fk --robot panda --q 0,0,0,0,0,0,0 --frame panda_link8", &out), 0);
  const auto at = out.find("\"panda_link8\"");
  ASSERT_NE(at, std::string::npos) << out;
  const auto pos = out.find("\"position\"", at);
  ASSERT_NE(pos, std::string::npos);
  std::string nums = out.substr(out.find('[', pos) + 1);
  nums = nums.substr(0, nums.find(']'));
  std::stringstream ss(nums);
  double p[3];
  char comma;
  ss >> p[0] >> comma >> p[1] >> comma >> p[2];
  EXPECT_NEAR(p[0], 0.088, 1e-4);
  EXPECT_NEAR(p[1], 0.0, 1e-4);
  EXPECT_NEAR(p[2], 0.926, 1e-4);
  EXPECT_NE(out.find("centre_of_mass"), std::string::npos);
}

TEST_F(RobotLoading, CliRobotInfoWorksForBothBuiltins) {
  for (const char* name : {"panda", "iiwa14"}) {
    std::string out;
    ASSERT_EQ(cli(std::string("robot-info --robot ") + name, &out), 0) << name;
    EXPECT_NE(out.find("\"dof\": 7"), std::string::npos) << out;
    EXPECT_NE(out.find("\"spheres\""), std::string::npos);
    EXPECT_NE(out.find("\"self_collision_pairs\""), std::string::npos);
  }
}

}  // namespace
}  // namespace vcmp
