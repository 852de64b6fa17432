// Scene files: obstacles and attachments as JSON (schema in docs/scene.md). Also reads the derived
// McVAMP files in ../shared/benchmarks/mcvamp (maze_scene.json, embedded_scenes.json#<scene>, iiwa.txt).
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "vcmp/collision/checker.hpp"
#include "vcmp/collision/environment.hpp"

namespace vcmp {

/// Obstacles of a scene document; `where` (usually the file name) starts every error message.
Environment environment_from_json(const nlohmann::json& scene, const std::string& where);
/// Attachments of a scene document (our `attachments` array, or the maze file's `attachment` block),
/// checked against the robot's frames.
std::vector<Attachment> attachments_from_json(const nlohmann::json& scene, const Model& model, const std::string& where);

/// Reads a scene file: a JSON scene, `embedded_scenes.json#<scene name>`, or a text file of
/// "cx, cy, cz, dx, dy, dz" boxes (full extents) per line.
Environment load_scene_file(const std::string& path);
/// The attachments a scene file declares (none for files without any).
std::vector<Attachment> load_scene_attachments(const std::string& path, const Model& model);

}  // namespace vcmp
