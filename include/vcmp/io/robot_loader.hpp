// Loading robot models: URDF (urdfdom) with optional SRDF (tinyxml2), or a built-in name.
#pragma once

#include <string>
#include <vector>

#include "vcmp/robot/model.hpp"

namespace vcmp {

/// Loads a URDF file; collision spheres come from <collision><geometry><sphere>.
Model load_urdf(const std::string& urdf_path, const std::string& srdf_path = "");
/// Loads URDF text; `source` names it in error messages.
Model load_urdf_string(const std::string& urdf_xml, const std::string& source = "<string>");
/// Adds the SRDF's <disable_collisions> pairs to the model.
void apply_srdf(Model& model, const std::string& srdf_path);

/// Names accepted by load_robot besides file paths.
std::vector<std::string> builtin_robots();
/// Directory holding the built-in robot files (VCMP_ROBOT_DIR overrides it).
std::string robot_directory();
/// A built-in robot by name, or a URDF path (with an optional SRDF path).
Model load_robot(const std::string& name_or_urdf, const std::string& srdf_path = "");

}  // namespace vcmp
