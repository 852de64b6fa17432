// Quick mode of `vcmp bench`: a few plane problems with vcmp and OMPL, every record complete,
// every vcmp path valid, and the report files written.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

int run(const std::string& args) {
  const std::string cmd = std::string(VCMP_CLI) + " " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(BenchSmoke, PlaneQuickMode) {
  const fs::path dir = fs::temp_directory_path() / "vcmp_bench_smoke";
  fs::remove_all(dir);
  ASSERT_EQ(run("bench --suite plane --limit 3 --planners vcmp,ompl --timeout 2 -o " + dir.string()), 0);
  std::ifstream in(dir / "results.jsonl");
  ASSERT_TRUE(in);
  int records = 0, vcmp_valid = 0;
  for (std::string line; std::getline(in, line);) {
    const auto r = nlohmann::json::parse(line);
    for (const char* k :
         {"planner", "index", "obstacles", "solved", "valid", "planning_time_ns", "iterations", "path_cost", "simplified_cost"})
      EXPECT_TRUE(r.contains(k)) << k << " missing in " << line;
    ++records;
    if (r["planner"] == "vcmp" && r["valid"].get<bool>()) ++vcmp_valid;
  }
  EXPECT_EQ(records, 6);
  EXPECT_EQ(vcmp_valid, 3);
  EXPECT_TRUE(fs::exists(dir / "meta.json"));
  EXPECT_TRUE(fs::exists(dir / "summary.json"));
  EXPECT_TRUE(fs::exists(dir / "report.md"));
  EXPECT_TRUE(fs::exists(dir / "cdf.png"));
  fs::remove_all(dir);
}

TEST(BenchSmoke, BadOptionsExit2) {
  EXPECT_EQ(run("bench --suite nope"), 2);
  EXPECT_EQ(run("bench --problems x.json --format mcvamp-cube"), 2);
  EXPECT_EQ(run("bench --suite plane --planners vcmp,rrt"), 2);
  EXPECT_EQ(run("bench --suite plane --first 1000"), 2);
}

}  // namespace
