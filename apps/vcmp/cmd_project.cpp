// `vcmp project`: projects one configuration onto a JSON constraint stack (double precision).
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "vcmp/io/constraints.hpp"
#include "vcmp/io/robot_loader.hpp"

namespace vcmp::cli {
namespace {

using json = nlohmann::json;

struct Options {
  std::string robot = "panda", srdf, constraints, q, method;
  int iterations = 0;
  double tolerance = 0;
  bool stacked = false;
};

const Register project_cmd{
    {"project", "Project a configuration onto a constraint stack; prints the result, iterations and residuals as JSON",
     [](CLI::App& app) -> std::function<int()> {
       auto o = std::make_shared<Options>();
       app.add_option("--robot", o->robot, "Built-in robot name or URDF path")->capture_default_str();
       app.add_option("--srdf", o->srdf, "SRDF path (with a URDF)");
       app.add_option("--constraints", o->constraints, "Constraint stack (JSON, see docs/constraints.md)")->required();
       app.add_option("--q", o->q, "Seed configuration q1,q2,... (rad, m)")->required();
       app.add_option("--method", o->method, "inner_lm, outer_lm or gradient_descent (default: the file's settings, else inner_lm)");
       app.add_option("--iterations", o->iterations, "Iteration cap (default: the file's settings, else 100)");
       app.add_option("--tolerance", o->tolerance, "Residual tolerance per constraint (default: the file's settings, else 1e-3)");
       app.add_flag("--stacked", o->stacked, "Step on all constraints together instead of cyclically");
       return [o] {
         auto model = std::make_shared<const Model>(load_robot(o->robot, o->srdf));
         const json doc = read_json_file(o->constraints);
         const ConstraintSet set = constraints_from_json(doc, model, o->constraints);
         ProjectionSettings st = projection_settings_from_json(doc, o->constraints);
         if (!o->method.empty()) st.method = projection_method_from_string(o->method);
         if (o->iterations < 0) throw Error("--iterations must be >= 1");
         if (o->iterations > 0) st.max_iterations = o->iterations;
         if (o->tolerance < 0) throw Error("--tolerance must be > 0");
         if (o->tolerance > 0) st.tolerance = o->tolerance;
         if (o->stacked) st.combination = ProjectionCombination::Stacked;
         std::vector<double> q = parse_vector(o->q, "--q");
         model->check_configuration(q, "--q");
         const std::vector<double> seed = q;
         ProjectionScratch<double> scratch(set);
         const bool ok = project(set, st, q.data(), scratch);
         const std::vector<double> v = violations(set, q);
         json residuals = json::array();
         for (std::size_t i = 0; i < set.size(); ++i)
           residuals.push_back({{"name", set[i].name}, {"residual", v[i]}, {"satisfied", v[i] <= st.tolerance}});
         json out{{"converged", ok},
                  {"q", q},
                  {"seed", seed},
                  {"iterations", scratch.iterations},
                  {"method", to_string(st.method)},
                  {"tolerance", st.tolerance},
                  {"residuals", residuals}};
         if (!ok) {
           std::string why;
           if (scratch.diverged)
             why = "moved farther than max_distance (" + std::to_string(st.max_distance) + ") from the seed";
           else
             why = "not within tolerance after " + std::to_string(scratch.iterations) + " iterations";
           for (std::size_t i = 0; i < set.size(); ++i)
             if (v[i] > st.tolerance) why += "; '" + set[i].name + "' residual " + std::to_string(v[i]);
           out["reason"] = why;
         }
         std::cout << out.dump(2) << "\n";
         if (!ok) std::cerr << "vcmp project: did not converge: " << out["reason"].get<std::string>() << "\n";
         return ok ? 0 : 1;
       };
     }}};

}  // namespace
}  // namespace vcmp::cli
