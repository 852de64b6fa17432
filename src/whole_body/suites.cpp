#include "vcmp/whole_body/suites.hpp"

#include "vcmp/io/problem.hpp"

namespace vcmp::whole_body {

std::vector<std::string> suite_names() { return {"bimanual", "humanoid"}; }

std::vector<SuiteTask> suite_tasks(const std::string& suite) {
  std::vector<std::string> names;
  if (suite == "bimanual")
    names = {"bimanual_top_to_middle", "bimanual_middle_to_bottom", "bimanual_bottom_to_top"};
  else if (suite == "humanoid")
    names = {"digit_standing_to_top", "digit_top_to_bottom", "digit_bottom_to_middle", "digit_middle_to_top"};
  else
    throw Error("unknown whole-body suite '" + suite + "' (expected bimanual or humanoid)");
  const std::string dir = example_directory() + "/whole_body/";
  // Digit's uniform samples lie far from its manifold (feet fixed, CoM over the support polygon, closed
  // loops): projected samples (a batch projected at once, the valid ones extended to directly) made
  // the suite 1.5-3x faster per task (docs/whole_body.md); two sample steps 0.84-0.86x CPU on top
  // (docs/benchmarks.md, Sample steps). The bimanual suite keeps plain samples and single steps.
  std::vector<std::string> settings;
  if (suite == "humanoid") settings = {"projected_samples=true", "sample_steps=2"};
  std::vector<SuiteTask> out;
  for (const auto& n : names) out.push_back({n, dir + n + ".json", settings});
  return out;
}

}  // namespace vcmp::whole_body
