// Python module `vcmp`: robot models and batched forward kinematics (here), planning problems
// (problem.cpp). A thin front end over the C++ API; errors raise vcmp.Error (a ValueError).
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"

using namespace vcmp;
using namespace vcmp::python;

namespace vcmp::python {
void bind_problem(py::module_& mod);
}

namespace {

// Rows of q (n x dof) -> frame poses (n x 7: x, y, z, qw, qx, qy, qz).
Array frame_poses(const Model& m, Array q, const std::string& frame) {
  const int f = m.frame_index(frame);
  const auto qs = rows(m, q, "q");
  Array out({static_cast<py::ssize_t>(qs.size()), py::ssize_t(7)});
  auto o = out.mutable_unchecked<2>();
  KinematicsData<double> d(m);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    forward_kinematics(m, qs[i].data(), d);
    const Transformd t = frame_pose(m, d, f);
    const auto w = to_quaternion(t);
    for (int k = 0; k < 3; ++k) o(static_cast<py::ssize_t>(i), k) = t.p[k];
    for (int k = 0; k < 4; ++k) o(static_cast<py::ssize_t>(i), 3 + k) = w[k];
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(vcmp, mod) {
  mod.doc() = "vcmp: vectorized constrained motion planning";
  py::register_exception<Error>(mod, "Error", PyExc_ValueError);
  py::class_<Model, std::shared_ptr<Model>>(mod, "Model")
      .def_readonly("name", &Model::name)
      .def_property_readonly("dof", &Model::dof_count)
      .def_property_readonly("joint_names",
                             [](const Model& m) {
                               std::vector<std::string> n;
                               for (const auto& d : m.dofs) n.push_back(d.name);
                               return n;
                             })
      .def_property_readonly("lower",
                             [](const Model& m) {
                               std::vector<double> v;
                               for (const auto& d : m.dofs) v.push_back(d.lower);
                               return v;
                             })
      .def_property_readonly("upper",
                             [](const Model& m) {
                               std::vector<double> v;
                               for (const auto& d : m.dofs) v.push_back(d.upper);
                               return v;
                             })
      .def_property_readonly("frames",
                             [](const Model& m) {
                               std::vector<std::string> n;
                               for (const auto& f : m.frames) n.push_back(f.name);
                               return n;
                             })
      .def_property_readonly("sphere_count", &Model::sphere_count)
      .def_readonly("total_mass", &Model::total_mass)
      .def("frame_poses", &frame_poses, py::arg("q"), py::arg("frame"),
           "Poses of `frame` for each row of q: array (n, 7) of x, y, z, qw, qx, qy, qz.");
  mod.def(
      "load_robot", [](const std::string& spec, const std::string& srdf) { return std::make_shared<Model>(load_robot(spec, srdf)); },
      py::arg("robot"), py::arg("srdf") = "", "A built-in robot by name (panda, iiwa14) or a URDF path.");
  mod.def("builtin_robots", &builtin_robots);
  bind_problem(mod);
}
