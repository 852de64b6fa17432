// `vcmp check`: is a configuration valid (joint limits, environment, self-collision, attachments)?
// Exit 0 valid, 1 invalid, 2 bad input.
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "vcmp/collision/checker.hpp"
#include "vcmp/io/robot_loader.hpp"
#include "vcmp/io/scene.hpp"

namespace vcmp::cli {
namespace {

using json = nlohmann::json;

const char* kind_name(CollisionReport::Kind k) {
  switch (k) {
    case CollisionReport::Kind::JointLimit:
      return "joint_limit";
    case CollisionReport::Kind::Environment:
      return "environment";
    case CollisionReport::Kind::SelfCollision:
      return "self_collision";
  }
  return "?";
}

json report_json(const CollisionReport& r) {
  json j{{"kind", kind_name(r.kind)}, {"message", r.message}};
  if (r.kind == CollisionReport::Kind::JointLimit) {
    j["joint"] = r.joint;
    j["joint_name"] = r.joint_name;
    j["value"] = r.value;
    j["limits"] = {r.lower, r.upper};
    return j;
  }
  j[r.link_is_attachment ? "attachment" : "link"] = r.link;
  j["sphere"] = r.sphere;
  if (r.kind == CollisionReport::Kind::Environment) {
    j["obstacle"] = r.other;
    j["obstacle_kind"] = shape_kind_name(r.obstacle_kind);
  } else {
    j[r.other_is_attachment ? "other_attachment" : "other_link"] = r.other;
    j["other_sphere"] = r.other_sphere;
  }
  j["overlap"] = -r.clearance;
  return j;
}

const Register check{{"check",
                      "Checks one configuration against joint limits, a scene (obstacles + attachments) and self-collision; prints JSON "
                      "(exit 0 valid, 1 invalid, 2 bad input)",
                      [](CLI::App& app) -> std::function<int()> {
                        struct Options {
                          std::string robot = "panda", srdf, scene, q;
                          bool no_self = false, text = false;
                        };
                        auto o = std::make_shared<Options>();
                        app.add_option("--robot", o->robot, "Built-in robot name or URDF path")->capture_default_str();
                        app.add_option("--srdf", o->srdf, "SRDF path (with a URDF)");
                        app.add_option("--scene", o->scene,
                                       "Scene JSON (docs/scene.md), FILE.json#SCENE for a file of several scenes, or a .txt box list");
                        app.add_option("--q", o->q, "Configuration q1,q2,... (rad, m)")->required();
                        app.add_flag("--no-self-collision", o->no_self, "Skip robot self-collision");
                        app.add_flag("--text", o->text, "Print one line of text instead of JSON");
                        return [o] {
                          auto model = std::make_shared<const Model>(load_robot(o->robot, o->srdf));
                          auto env = std::make_shared<const Environment>(o->scene.empty() ? Environment() : load_scene_file(o->scene));
                          const auto atts = o->scene.empty() ? std::vector<Attachment>{} : load_scene_attachments(o->scene, *model);
                          const CollisionModel cm(model, env, atts, !o->no_self);
                          const std::vector<double> q = parse_vector(o->q, "--q");
                          const auto report = cm.explain(q);  // validates q (length, finite values)
                          if (o->text) {
                            std::cout << (report ? "invalid: " + report->message : std::string("valid")) << "\n";
                          } else {
                            json out{{"robot", model->name}, {"scene", o->scene}, {"obstacles", env->size()}, {"q", q}, {"valid", !report}};
                            json names = json::array();
                            for (const auto& a : atts) names.push_back(a.name);
                            out["attachments"] = names;
                            if (report) out["violation"] = report_json(*report);
                            std::cout << out.dump(2) << "\n";
                          }
                          return report ? 1 : 0;
                        };
                      }}};

}  // namespace
}  // namespace vcmp::cli
