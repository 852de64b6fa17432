// Named whole-body benchmark tasks, for `vcmp bench --suite bimanual|humanoid`.
#pragma once

#include <string>
#include <vector>

namespace vcmp::whole_body {

struct SuiteTask {
  std::string name;  // e.g. "bimanual_top_to_middle"
  std::string file;  // problem file (absolute path under the example directory)
  /// Planner settings of the suite ("key=value", as `--set`), applied over the problem file's and
  /// before the command line's: e.g. "projected_samples=true" for the humanoid suite.
  std::vector<std::string> settings;
};

/// Tasks of suite "bimanual" (3 shelf tasks) or "humanoid" (the Digit box-transport sequence standing -> top ->
/// bottom -> middle -> top, 4 segments); throws Error otherwise.
std::vector<SuiteTask> suite_tasks(const std::string& suite);
/// Names accepted by suite_tasks.
std::vector<std::string> suite_names();

}  // namespace vcmp::whole_body
