// `vcmp quasi-static PROBLEM RESULT`: whole-body check of a result's paths (feet, CoM margin,
// loop lengths, hand relative pose, collisions at every waypoint and interpolated point).
#include <iostream>

#include "command.hpp"
#include "vcmp/whole_body/quasi_static.hpp"

namespace vcmp::cli {
namespace {

const Register quasi_static{
    {"quasi-static",
     "Whole-body check of a result: worst feet pose error, CoM margin, loop length error, hand relative pose error, collision; exit 1 "
     "on a violation",
     [](CLI::App& app) -> std::function<int()> {
       auto problem = std::make_shared<std::string>();
       auto result = std::make_shared<std::string>();
       app.add_option("problem", *problem, "Problem JSON file")->required();
       app.add_option("result", *result, "Result JSON written by vcmp plan -o")->required();
       return [=] {
         const Problem p = load_problem(*problem);
         bool ok = true;
         for (const char* key : {"path", "simplified"}) {
           const auto path = read_result_path(*result, key);
           const auto r = whole_body::quasi_static_check(p, path, p.settings.resolution);
           std::cout << key << ": " << r.text(p.projection.check_tolerance);
           ok = ok && r.ok(p.projection.check_tolerance);
         }
         return ok ? 0 : 1;
       };
     }}};

}  // namespace
}  // namespace vcmp::cli
