// Quick mode of `vcmp bench`: a few plane problems with vcmp and OMPL, every record complete,
// every vcmp path valid, and the report files written; a whole-body suite (tasks x seeds, the
// quasi-static check); the OMPL subset option; tools/reproduce_benchmarks.sh --quick.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

int run(const std::string& args) {
  const std::string cmd = std::string(VCMP_CLI) + " " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(BenchSmoke, PlaneQuickMode) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_" + std::to_string(::getpid()));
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

std::vector<nlohmann::json> records(const fs::path& dir) {
  std::vector<nlohmann::json> out;
  std::ifstream in(dir / "results.jsonl");
  for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line));
  return out;
}

TEST(BenchSmoke, BimanualTasksAndSeeds) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_bimanual_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(run("bench --suite bimanual --seeds 2 --planners vcmp,vcmp-one-stage --timeout 5 -o " + dir.string()), 0);
  const auto rs = records(dir);
  ASSERT_EQ(rs.size(), 12u);  // 3 tasks x 2 seeds x 2 planners
  std::set<std::string> tasks;
  for (const auto& r : rs) {
    tasks.insert(r.at("task").get<std::string>());
    if (r.at("planner") == "vcmp") {  // the ablation's paths are re-checked too, but not asserted here
      EXPECT_TRUE(r.at("valid").get<bool>()) << r.dump();
      EXPECT_TRUE(r.at("quasi_static_ok").get<bool>()) << r.dump();
    }
    EXPECT_LT(r.at("index").get<int>(), 2);
  }
  EXPECT_EQ(tasks.size(), 3u);
  std::ifstream summary(dir / "summary.json");
  const auto s = nlohmann::json::parse(summary);
  EXPECT_TRUE(s["suites"].contains("bimanual/bimanual_top_to_middle"));
  EXPECT_TRUE(s["suites"]["bimanual/bimanual_top_to_middle"][0].contains("std_ms"));
  fs::remove_all(dir);
}

TEST(BenchSmoke, BaselineLimitRunsOmplOnAPrefix) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_subset_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(run("bench --suite pp --limit 3 --baseline-limit 1 --planners vcmp,ompl --timeout 2 --meta commit=test -o " + dir.string()), 0);
  const auto rs = records(dir);
  int ompl = 0;
  for (const auto& r : rs) ompl += r.at("planner") == "ompl";
  EXPECT_EQ(rs.size(), 4u);
  EXPECT_EQ(ompl, 1);
  std::ifstream in(dir / "meta.json");
  const auto meta = nlohmann::json::parse(in);
  EXPECT_EQ(meta.at("commit"), "test");
  for (const char* k : {"cpu", "cores", "date", "load_average_start", "load_average_end", "ompl_delta", "ompl_range", "ompl_lambda",
                        "ompl_sampler", "ompl_interpolation", "baseline_limit"})
    EXPECT_TRUE(meta.contains(k)) << k;
  for (const auto& r : rs)
    if (r.at("planner") == "ompl") EXPECT_GT(r.at("ompl_stats").at("projections").get<long>(), 0) << r.dump();
  fs::remove_all(dir);
}

// --seeds N on a Panda suite: N vcmp runs per problem with distinct seeds (run 0 the one-run seed), OMPL once;
// the report compares per-problem means of vcmp's successful runs, in wall and thread CPU time (recomputed here
// from results.jsonl).
TEST(BenchSmoke, SeveralVcmpSeedsPerProblem) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_seeds_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(run("bench --suite pp --limit 3 --seeds 3 --planners vcmp,ompl --timeout 2 -o " + dir.string()), 0);
  const auto rs = records(dir);
  ASSERT_EQ(rs.size(), 12u);  // 3 problems x (3 vcmp runs + 1 OMPL run)
  std::set<std::uint64_t> seeds;
  std::map<long, std::vector<double>> vcmp_ms, vcmp_cpu;
  std::map<long, double> ompl_ms, ompl_cpu, first_cpu;  // first_cpu: vcmp's run 0 of each problem
  std::vector<double> first_runs, later_runs;           // CPU ms of the successful vcmp runs by order
  for (const auto& r : rs) {
    const long i = r.at("index").get<long>();
    const bool good = r.at("solved").get<bool>() && r.at("valid").get<bool>();
    if (r.at("planner") == "vcmp") {
      const auto seed = r.at("seed").get<std::uint64_t>();
      seeds.insert(seed);
      if (r.at("repeat").get<long>() == 0) EXPECT_EQ(seed, 1u + static_cast<std::uint64_t>(i));
      if (good) vcmp_ms[i].push_back(r.at("planning_time_ns").get<double>());
      if (good) vcmp_cpu[i].push_back(r.at("cpu_time_ns").get<double>());
      if (good && r.at("repeat").get<long>() == 0) first_cpu[i] = r.at("cpu_time_ns").get<double>();
      if (good) (r.at("repeat").get<long>() == 0 ? first_runs : later_runs).push_back(r.at("cpu_time_ns").get<double>() / 1e6);
      EXPECT_GT(r.at("cpu_time_ns").get<double>(), 0) << r.dump();
      // the planning interval on the CPU clock: within its wall time, and within the whole plan() call
      EXPECT_LE(r.at("cpu_time_ns").get<double>(), r.at("planning_time_ns").get<double>() + 1e5) << r.dump();
      EXPECT_GE(r.at("plan_call_cpu_ns").get<double>(), r.at("cpu_time_ns").get<double>()) << r.dump();
    } else {
      EXPECT_FALSE(r.contains("repeat")) << r.dump();
      if (good) ompl_ms[i] = r.at("planning_time_ns").get<double>();
      if (good) ompl_cpu[i] = r.at("cpu_time_ns").get<double>();
      // one thread over the same interval: CPU time within wall time (plus clock granularity)
      EXPECT_GT(r.at("cpu_time_ns").get<double>(), 0) << r.dump();
      EXPECT_LE(r.at("cpu_time_ns").get<double>(), r.at("planning_time_ns").get<double>() + 1e5) << r.dump();
    }
  }
  EXPECT_EQ(seeds.size(), 9u);
  std::vector<double> mine, theirs, mine_cpu, theirs_cpu;
  auto mean = [](const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x;
    return sum / static_cast<double>(v.size());
  };
  for (const auto& [i, t] : ompl_ms)
    if (vcmp_ms.count(i)) {
      mine.push_back(mean(vcmp_ms[i]));
      theirs.push_back(t);
      mine_cpu.push_back(mean(vcmp_cpu[i]));
      theirs_cpu.push_back(ompl_cpu[i]);
    }
  std::ifstream in(dir / "summary.json");
  const auto s = nlohmann::json::parse(in);
  const auto& rows = s.at("suites").at("pp");
  bool found = false;
  for (const auto& row : rows)
    if (row.at("planner") == "ompl" && row.at("bin") == "all" && !mine.empty()) {
      found = true;
      EXPECT_EQ(row.at("both_solved").get<std::size_t>(), mine.size());  // problems, not runs
      double a = 0, b = 0;
      for (std::size_t k = 0; k < mine.size(); ++k) a += mine[k], b += theirs[k];
      EXPECT_NEAR(row.at("speedup_of_reference_mean").get<double>(), b / a, 1e-9 * b / a);
      const double cpu = mean(theirs_cpu) / mean(mine_cpu);
      EXPECT_NEAR(row.at("cpu_speedup_of_reference_mean").get<double>(), cpu, 1e-9 * cpu);
    }
  EXPECT_EQ(found, !mine.empty());
  // vcmp's first runs (cold) and later runs (warm) apart: their medians, and OMPL's CPU speed-up over the first runs.
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const std::size_t k = v.size();
    return k % 2 ? v[k / 2] : (v[k / 2 - 1] + v[k / 2]) / 2;
  };
  ASSERT_FALSE(first_runs.empty());
  ASSERT_FALSE(later_runs.empty());
  double first_mine = 0, first_theirs = 0;
  for (const auto& [i, t] : ompl_cpu)
    if (first_cpu.count(i)) first_mine += first_cpu[i], first_theirs += t;
  for (const auto& row : rows) {
    if (row.at("bin") != "all") continue;
    if (row.at("planner") == "vcmp") {
      const auto& by = row.at("runs_by_order");
      EXPECT_NEAR(by.at("first").at("cpu_median_ms").get<double>(), median(first_runs), 1e-12);
      EXPECT_NEAR(by.at("later").at("cpu_median_ms").get<double>(), median(later_runs), 1e-12);
      EXPECT_EQ(by.at("first").at("runs").get<std::size_t>(), 3u);
      EXPECT_EQ(by.at("later").at("runs").get<std::size_t>(), 6u);
    } else if (first_mine > 0) {
      const double want = first_theirs / first_mine;
      EXPECT_NEAR(row.at("cpu_speedup_by_reference_runs").at("first").at("mean").get<double>(), want, 1e-9 * want);
    }
  }
  std::ifstream m(dir / "meta.json");
  EXPECT_TRUE(nlohmann::json::parse(m).contains("vcmp_seeds_per_problem"));
  fs::remove_all(dir);
}

TEST(BenchSmoke, StatsOption) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_stats_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(run("bench --suite lp --first 40 --limit 2 --planners vcmp,ompl --timeout 2 --stats -o " + dir.string()), 0);
  const auto rs = records(dir);
  ASSERT_EQ(rs.size(), 4u);
  for (const auto& r : rs) {
    if (r.at("planner") != "vcmp") {
      EXPECT_FALSE(r.contains("stats")) << r.dump();
      continue;
    }
    const auto& st = r.at("stats");
    EXPECT_EQ(st.size(), 29u) << st.dump();
    // A problem with 80 cubes takes more than the direct edge: extends, each with projections and checks.
    EXPECT_GT(st.at("extends").get<long>(), 0) << st.dump();
    EXPECT_GE(st.at("projection_iterations").get<long>(), st.at("projections").get<long>());
    EXPECT_GT(st.at("validity_batches").get<long>(), 0);
    EXPECT_EQ(st.at("direct_edges").get<long>(), 1);
  }
  fs::remove_all(dir);
  ASSERT_EQ(run("bench --suite lp --first 40 --limit 1 --planners vcmp --timeout 2 -o " + dir.string()), 0);
  EXPECT_FALSE(records(dir).at(0).contains("stats"));
}

// Problems loaded once per file and robot (the default) or afresh each (--reload): the same runs.
TEST(BenchSmoke, ReloadGivesTheSameRuns) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_reload_" + std::to_string(::getpid()));
  for (const std::string suite : {"maze --first 8 --limit 2", "pp --first 30 --limit 3"}) {
    SCOPED_TRACE(suite);
    std::vector<nlohmann::json> runs[2];
    for (int reload = 0; reload < 2; ++reload) {
      fs::remove_all(dir);
      ASSERT_EQ(
          run("bench --suite " + suite + " --planners vcmp --timeout 3 --seed 4" + (reload ? " --reload" : "") + " -o " + dir.string()), 0);
      runs[reload] = records(dir);
      std::ifstream m(dir / "meta.json");
      EXPECT_EQ(nlohmann::json::parse(m).at("problem_loading").get<std::string>().find("--reload") != std::string::npos, reload == 1);
    }
    ASSERT_EQ(runs[0].size(), runs[1].size());
    ASSERT_FALSE(runs[0].empty());
    for (std::size_t k = 0; k < runs[0].size(); ++k) {
      const auto &a = runs[0][k], &b = runs[1][k];
      for (const char* key : {"index", "obstacles", "solved", "valid", "iterations", "nodes", "path_cost", "simplified_cost"})
        EXPECT_EQ(a.at(key), b.at(key)) << key << ": " << a.dump() << " / " << b.dump();
    }
  }
  fs::remove_all(dir);
}

// --order planner (the default): every vcmp run before the first OMPL run; --order problem: both planners on
// a problem before the next. The same vcmp plans either way (each run has its own seed).
TEST(BenchSmoke, JobOrder) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_order_" + std::to_string(::getpid()));
  std::vector<nlohmann::json> runs[2];
  for (int by_problem = 0; by_problem < 2; ++by_problem) {
    fs::remove_all(dir);
    ASSERT_EQ(run("bench --suite pp --limit 3 --planners vcmp,ompl --timeout 2" + std::string(by_problem ? " --order problem" : "") +
                  " -o " + dir.string()),
              0);
    runs[by_problem] = records(dir);
    ASSERT_EQ(runs[by_problem].size(), 6u);
    std::string order;
    for (const auto& r : runs[by_problem]) order += r.at("planner") == "vcmp" ? 'v' : 'o';
    EXPECT_EQ(order, by_problem ? "vovovo" : "vvvooo");
    for (std::size_t k = 0; k < 6; ++k) {
      const auto& r = runs[by_problem][k];
      EXPECT_EQ(r.at("index").get<std::size_t>(), by_problem ? k / 2 : k % 3) << r.dump();
    }
    std::ifstream m(dir / "meta.json");
    const std::string job_order = nlohmann::json::parse(m).at("job_order").get<std::string>();
    EXPECT_NE(job_order.find(by_problem ? "--order problem" : "--order planner"), std::string::npos) << job_order;
  }
  for (const auto& a : runs[0]) {
    if (a.at("planner") != "vcmp") continue;
    for (const auto& b : runs[1])
      if (b.at("planner") == "vcmp" && b.at("index") == a.at("index"))
        for (const char* key : {"seed", "solved", "valid", "iterations", "nodes", "path_cost"}) EXPECT_EQ(a.at(key), b.at(key)) << key;
  }
  fs::remove_all(dir);
}

// --baseline-seeds B: B runs of OMPL per problem (repeat 0..B-1, distinct draws of its generator); the report
// counts problems, not runs, in both_solved.
TEST(BenchSmoke, SeveralBaselineRunsPerProblem) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_bseeds_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(run("bench --suite pp --limit 2 --planners vcmp,ompl --baseline-seeds 3 --timeout 2 -o " + dir.string()), 0);
  const auto rs = records(dir);
  ASSERT_EQ(rs.size(), 8u);  // 2 problems x (1 vcmp run + 3 OMPL runs)
  std::map<long, std::set<long>> repeats;
  std::map<long, std::set<long>> projections;
  std::set<long> solved_by_both;
  std::map<long, int> vcmp_ok, ompl_ok;
  for (const auto& r : rs) {
    const long i = r.at("index").get<long>();
    const bool good = r.at("solved").get<bool>() && r.at("valid").get<bool>();
    if (r.at("planner") == "vcmp") {
      EXPECT_FALSE(r.contains("repeat")) << r.dump();
      vcmp_ok[i] += good;
      continue;
    }
    repeats[i].insert(r.at("repeat").get<long>());
    projections[i].insert(r.at("ompl_stats").at("projections").get<long>());
    ompl_ok[i] += good;
  }
  for (long i : {0L, 1L}) {
    EXPECT_EQ(repeats[i], (std::set<long>{0, 1, 2})) << i;
    EXPECT_GT(projections[i].size(), 1u) << "the runs of problem " << i << " drew the same numbers";
    if (vcmp_ok[i] && ompl_ok[i]) solved_by_both.insert(i);
  }
  std::ifstream in(dir / "summary.json");
  const auto summary = nlohmann::json::parse(in);
  ASSERT_FALSE(solved_by_both.empty());  // two problems without cubes
  int rows = 0;
  for (const auto& row : summary.at("suites").at("pp")) {
    if (row.at("planner") != "ompl" || row.at("bin") != "all") continue;
    ++rows;
    EXPECT_EQ(row.at("both_solved").get<std::size_t>(), solved_by_both.size());
  }
  EXPECT_EQ(rows, 1);
  std::ifstream m(dir / "meta.json");
  EXPECT_TRUE(nlohmann::json::parse(m).contains("baseline_runs_per_problem"));
  fs::remove_all(dir);
}

// A problem whose goal is invalid for the robot model (lpo problem 27: panda_link5 of the spherized Panda touches a
// cube at the goal) counts as attempted and unsolved, in its obstacle bin, and the report is still written.
TEST(BenchSmoke, InvalidEndpointIsAnUnsolvedAttempt) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_invalid_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string robot = std::string(" --robot ") + VCMP_SHARED_DIR + "/robots/panda/panda_spherized.urdf --srdf " + VCMP_SHARED_DIR +
                            "/robots/panda/panda.srdf";
  ASSERT_EQ(run("bench --suite lpo --first 26 --limit 2 --planners vcmp --timeout 2" + robot + " -o " + dir.string()), 0);
  std::ifstream suite(std::string(VCMP_SOURCE_DIR) + "/examples/benchmarks/lines_held.json");
  const auto problems = nlohmann::json::parse(suite);
  const auto rs = records(dir);
  ASSERT_EQ(rs.size(), 2u);
  for (const auto& r : rs) {
    const auto i = r.at("index").get<std::size_t>();
    EXPECT_EQ(r.at("obstacles").get<std::size_t>(), problems.at(i).at("cuboid_obstacles").size()) << r.dump();
    if (i != 27) continue;
    EXPECT_FALSE(r.at("solved").get<bool>());
    EXPECT_FALSE(r.at("valid").get<bool>());
    EXPECT_NE(r.at("reason").get<std::string>().find("goal is invalid"), std::string::npos) << r.dump();
  }
  std::ifstream in(dir / "summary.json");
  ASSERT_TRUE(in);
  std::size_t attempted = 0;
  const auto summary = nlohmann::json::parse(in);
  for (const auto& row : summary.at("suites").at("lpo"))
    if (row.at("bin") == "all") attempted = row.at("attempted").get<std::size_t>();
  EXPECT_EQ(attempted, 2u);
  EXPECT_TRUE(fs::exists(dir / "report.md"));
  fs::remove_all(dir);
}

TEST(BenchSmoke, ReproduceScriptQuickMode) {
  const fs::path dir = fs::temp_directory_path() / ("vcmp_bench_smoke_quick_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string cmd = std::string("bash ") + VCMP_SOURCE_DIR + "/tools/reproduce_benchmarks.sh --quick --vcmp " + VCMP_CLI + " --out " +
                          dir.string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_TRUE(fs::exists(dir / "README.md"));
  for (const char* run : {"plane-builtin", "maze-builtin", "pp-builtin", "bimanual"}) {
    EXPECT_TRUE(fs::exists(dir / run / "report.md")) << run;
    EXPECT_TRUE(fs::exists(dir / run / "meta.json")) << run;
  }
  fs::remove_all(dir);
}

TEST(BenchSmoke, BadOptionsExit2) {
  EXPECT_EQ(run("bench --suite nope"), 2);
  EXPECT_EQ(run("bench --problems x.json --format mcvamp-cube"), 2);
  EXPECT_EQ(run("bench --suite plane --planners vcmp,rrt"), 2);
  EXPECT_EQ(run("bench --suite plane --first 1000"), 2);
  EXPECT_EQ(run("bench --suite bimanual --seeds 0"), 2);
  EXPECT_EQ(run("bench --suite plane --seeds 0"), 2);
  EXPECT_EQ(run("bench --suite humanoid --robot panda"), 2);
  EXPECT_EQ(run("bench --suite plane --meta nokey"), 2);
  EXPECT_EQ(run("bench --suite plane --ompl-interpolation sideways"), 2);
  EXPECT_EQ(run("bench --suite plane --ompl-lambda 0.5"), 2);
  EXPECT_EQ(run("bench --suite plane --order random"), 2);
  EXPECT_EQ(run("bench --suite plane --baseline-seeds 0"), 2);
  EXPECT_EQ(run("bench --suite bimanual --baseline-seeds 2"), 2);
}

}  // namespace
