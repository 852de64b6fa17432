// Python bindings: models, batched forward kinematics.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "vcmp/io/robot_loader.hpp"
#include "vcmp/robot/kinematics.hpp"

namespace py = pybind11;
using namespace vcmp;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Rows of q (n x dof) -> frame poses (n x 7: x, y, z, qw, qx, qy, qz).
Array frame_poses(const Model& m, Array q, const std::string& frame) {
  if (q.ndim() == 1) q = q.reshape({py::ssize_t(1), q.shape(0)});
  if (q.ndim() != 2 || q.shape(1) != m.dof_count())
    throw Error("q must have shape (n, " + std::to_string(m.dof_count()) + ") for robot '" + m.name + "'");
  const int f = m.frame_index(frame);
  const auto n = q.shape(0);
  Array out({n, py::ssize_t(7)});
  auto in = q.unchecked<2>();
  auto o = out.mutable_unchecked<2>();
  KinematicsData<double> d(m);
  std::vector<double> row(m.dof_count());
  for (py::ssize_t i = 0; i < n; ++i) {
    for (int j = 0; j < m.dof_count(); ++j) row[j] = in(i, j);
    m.check_configuration(row, "q[" + std::to_string(i) + "]");
    forward_kinematics(m, row.data(), d);
    const Transformd t = frame_pose(m, d, f);
    const auto w = to_quaternion(t);
    for (int k = 0; k < 3; ++k) o(i, k) = t.p[k];
    for (int k = 0; k < 4; ++k) o(i, 3 + k) = w[k];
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
}
