// Every planner and projection setting a problem file accepts (settings_json lists them all) is in
// the JSON Schema (schema/problem.schema.json, whose planner and projection objects allow no other
// keys) and in docs/problem.md, and the schema names no setting the loader would reject. (The schema
// lacked direct_edge and edge_probes until projected_samples was added.)
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>

#include "vcmp/io/problem.hpp"

using namespace vcmp;
using json = nlohmann::json;

TEST(Settings, SchemaAndDocsListEverySetting) {
  const std::string src = std::string(VCMP_SOURCE_DIR) + "/";
  const std::string text =
      R"({"import": {"format": "mcvamp-line", "problems": ")" + src + R"(examples/benchmarks/lines.json", "index": 3}})";
  const Problem p = load_problem_string(text, "import.json", src);
  std::set<std::string> planner, projection;
  const json all = json::parse(settings_json(p));
  for (const auto& [key, value] : all.items()) {
    (void)value;
    if (key.rfind("projection.", 0) == 0)
      projection.insert(key.substr(11));
    else
      planner.insert(key);
  }
  EXPECT_TRUE(planner.count("projected_samples"));
  std::ifstream sf(src + "schema/problem.schema.json");
  const json schema = json::parse(sf);
  std::set<std::string> s_planner, s_projection;
  for (const auto& [key, value] : schema["$defs"]["planner"]["properties"].items()) (void)value, s_planner.insert(key);
  for (const auto& [key, value] : schema["$defs"]["projection"]["properties"].items()) (void)value, s_projection.insert(key);
  EXPECT_EQ(schema["$defs"]["planner"]["additionalProperties"], false);
  EXPECT_EQ(s_planner, planner);
  EXPECT_EQ(s_projection, projection);
  std::ifstream df(src + "docs/problem.md");
  std::stringstream docs;
  docs << df.rdbuf();
  for (const auto& k : planner) EXPECT_NE(docs.str().find("`" + k + "`"), std::string::npos) << k;
  for (const auto& k : projection) EXPECT_NE(docs.str().find("`" + k + "`"), std::string::npos) << k;
}
