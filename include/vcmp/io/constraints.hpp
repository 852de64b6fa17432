// JSON constraint stacks (format in docs/constraints.md). Errors name the file, the constraint
// (index and name) and the field.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "vcmp/constraint/constraint_set.hpp"
#include "vcmp/projection/project.hpp"

namespace vcmp {

/// Builds a ConstraintSet from {"constraints": [...]} (or a bare array); `where` prefixes errors.
ConstraintSet constraints_from_json(const nlohmann::json& j, std::shared_ptr<const Model> model, const std::string& where);
/// Reads the optional "settings" object (missing fields keep their defaults).
ProjectionSettings projection_settings_from_json(const nlohmann::json& j, const std::string& where, ProjectionSettings base = {});
/// Reads a JSON file (errors name the path and the parse position).
nlohmann::json read_json_file(const std::string& path);

}  // namespace vcmp
