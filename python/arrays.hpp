// numpy <-> library conversions shared by the binding files.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "vcmp/robot/model.hpp"

namespace vcmp::python {

namespace py = pybind11;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// Rows of q as configurations of m: q is (dof,) or (n, dof), every value finite (joint limits are
/// the caller's concern). vcmp.Error names the argument, row and joint.
inline std::vector<std::vector<double>> rows(const Model& m, Array q, const std::string& what) {
  if (q.ndim() == 1) q = q.reshape({py::ssize_t(1), q.shape(0)});
  if (q.ndim() != 2 || q.shape(1) != m.dof_count())
    throw Error(what + " must have shape (n, " + std::to_string(m.dof_count()) + ") or (" + std::to_string(m.dof_count()) +
                ",) for robot '" + m.name + "'");
  auto in = q.unchecked<2>();
  std::vector<std::vector<double>> out(static_cast<std::size_t>(q.shape(0)), std::vector<double>(m.dof_count()));
  for (py::ssize_t i = 0; i < q.shape(0); ++i) {
    for (int j = 0; j < m.dof_count(); ++j) out[i][j] = in(i, j);
    m.check_configuration(out[i], what + "[" + std::to_string(i) + "]");
  }
  return out;
}

/// Configurations as an (n, dof) array.
inline Array to_array(const std::vector<std::vector<double>>& path, int dof) {
  Array a({static_cast<py::ssize_t>(path.size()), static_cast<py::ssize_t>(dof)});
  auto o = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < path.size(); ++i)
    for (int j = 0; j < dof; ++j) o(static_cast<py::ssize_t>(i), j) = path[i][j];
  return a;
}

inline Array to_array(const std::vector<double>& q) {
  Array a(static_cast<py::ssize_t>(q.size()));
  std::copy(q.begin(), q.end(), a.mutable_data());
  return a;
}

}  // namespace vcmp::python
