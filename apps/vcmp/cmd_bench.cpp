// `vcmp bench`: runs a benchmark suite or problem file with vcmp and the OMPL baselines, re-validates
// every path with the independent checker (whole-body suites: also the quasi-static check), and writes
// results.jsonl, meta.json, summary.json, report.md and CDF plots (tools/bench_report.py).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "command.hpp"
#include "vcmp/io/constraints.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/io/scene.hpp"
#include "vcmp/whole_body/quasi_static.hpp"
#include "vcmp/whole_body/suites.hpp"
#if defined(VCMP_HAVE_OMPL)
#include "ompl_planner.hpp"
#endif

#ifndef VCMP_TOOLS_DIR
#define VCMP_TOOLS_DIR ""
#endif
#ifndef VCMP_SHARED_DIR
#define VCMP_SHARED_DIR ""
#endif

namespace vcmp::cli {
namespace {

using json = nlohmann::json;
namespace fs = std::filesystem;

struct BenchOptions {
  std::string suite, problems, format, scene, robot, srdf, out;
  bool keep_orientation = false, save_paths = false, stats = false;
  bool reload = false;            // every problem loaded afresh (its file parsed, the robot loaded), as before the LoadCache
  std::string order = "planner";  // planner: each planner over all problems in turn; problem: all planners per problem
  long limit = 0, first = 0, baseline_limit = 0;
  long baseline_seeds = 1;  // Panda suites: runs of each OMPL planner per problem
  long seeds = -1;          // whole-body: seeds per task (unset: 30); Panda suites: vcmp runs per problem (unset: 1)
  int threads = 1;
  std::string planners = "vcmp,ompl";
  double timeout = 10.0;
  double baseline_timeout = 0;                             // OMPL planners' timeout (0: --timeout)
  double ompl_delta = 0, ompl_range = 0, ompl_lambda = 0;  // 0: the suite's tuned value (ompl_tuning)
  std::string ompl_interpolation;                          // stock or truncated ("": the suite's)
  bool ompl_stock_sampler = false;                         // OMPL's ProjectedStateSampler (clamps off the manifold)
  std::uint64_t seed = 1;
  std::vector<std::string> set, meta;
};

std::string shared_dir() {
  if (const char* e = std::getenv("VCMP_SHARED_DIR"); e && *e) return e;
  return VCMP_SHARED_DIR;
}

bool whole_body_suite(const std::string& s) { return s == "bimanual" || s == "humanoid"; }

// OMPL's ProjectedStateSpace delta and RRTConnect range per suite, chosen by the sweep
// (tools/ompl_sweep.py; table and criterion in docs/benchmarks.md).
struct OmplTuning {
  double delta, range, lambda = 2.0;
};
OmplTuning ompl_tuning(const std::string& suite, bool keep_orientation) {
  // Sweep of 2026-12-14 (results/ompl-sweep/): delta {0.05, 0.1, 0.2} x range {0.5, 1, 2}.
  if (suite == "plane") return keep_orientation ? OmplTuning{0.2, 2.0} : OmplTuning{0.2, 2.0};
  if (suite == "lp" || suite == "lpo") return {0.2, 1.0};
  if (suite == "pp") return {0.05, 2.0};
  if (suite == "ppo") return {0.1, 2.0};
  // maze, bimanual, humanoid: no cell of the sweep solved any problem; the reference setting.
  return {0.1, 1.0};
}

// RRTConnect's extension on the manifold: truncated on the whole-body suites, where the stock walk to
// the sample stalls before it and the trees stay at a few states (docs/benchmarks.md).
bool ompl_truncated(const BenchOptions& o, const std::string& suite) {
  if (o.ompl_interpolation.empty()) return whole_body_suite(suite);
  return o.ompl_interpolation == "truncated";
}

struct SuiteSpec {
  std::string name, format, problems, scene;
  bool keep_orientation = false;             // use the file's orientation bounds as they are
  std::vector<whole_body::SuiteTask> tasks;  // whole-body suites: one problem file per task
};

SuiteSpec suite_spec(const BenchOptions& o) {
  if (!o.suite.empty()) {
    if (!o.problems.empty()) throw Error("--suite and --problems cannot be given together");
    const std::string b = shared_dir() + "/benchmarks/mcvamp/";
    if (o.suite == "plane") return {"plane", "mcvamp-plane", b + "plane_problems_sample.json", ""};
    if (o.suite == "maze") return {"maze", "mcvamp-maze", b + "maze_pen_problems.json", b + "maze_scene.json"};
    // Generated suites (`vcmp generate`), shipped in examples/benchmarks/; the files hold the
    // orientation bounds as the published files do: lp/pp replace the rotation bounds with +-1000
    // (position only, as the plane suite), lpo/ppo keep them.
    for (const char* g : {"lp", "lpo", "pp", "ppo"})
      if (o.suite == g) {
        const bool held = std::string(g).back() == 'o';
        return {g, g[0] == 'l' ? "mcvamp-line" : "mcvamp-plane",
                example_directory() + "/benchmarks/" + (g[0] == 'l' ? "lines" : "planes") + (held ? "_held" : "") + ".json", "", held};
      }
    if (whole_body_suite(o.suite)) {
      if (!o.robot.empty() || !o.srdf.empty()) throw Error("--robot/--srdf: suite '" + o.suite + "' names its robot in its problem files");
      if (o.keep_orientation) throw Error("--keep-orientation is only used with plane and line problems");
      SuiteSpec s{o.suite, "whole-body", "", ""};
      s.tasks = whole_body::suite_tasks(o.suite);
      return s;
    }
    throw Error("--suite '" + o.suite + "' is unknown (available: plane, maze, lp, lpo, pp, ppo, bimanual, humanoid)");
  }
  if (o.problems.empty()) throw Error("give --suite NAME or --problems FILE --format FORMAT");
  if (o.format != "mcvamp-plane" && o.format != "mcvamp-line" && o.format != "mcvamp-maze")
    throw Error("--format '" + o.format + "' is unknown (mcvamp-plane, mcvamp-line, mcvamp-maze)");
  if (o.format == "mcvamp-maze" && o.scene.empty()) throw Error("--format mcvamp-maze needs --scene FILE (the maze scene)");
  if (o.format != "mcvamp-maze" && !o.scene.empty()) throw Error("--scene is only used with --format mcvamp-maze");
  return {fs::path(o.problems).stem().string(), o.format, o.problems, o.scene};
}

// The obstacle count of each problem in the file, read without loading the problems (a record of a
// problem that cannot be loaded, e.g. with an invalid start for this robot, still has its bin):
// plane/line problems list their cuboids, the maze problems share the scene's obstacles.
std::vector<long> obstacle_counts(const SuiteSpec& s) {
  const json j = read_json_file(s.problems);
  if (!j.is_array()) throw Error(s.problems + ": expected a JSON array of problems");
  if (s.format == "mcvamp-maze") return std::vector<long>(j.size(), static_cast<long>(load_scene_file(s.scene).size()));
  std::vector<long> out;
  for (const json& p : j) {
    const bool listed = p.is_object() && p.contains("cuboid_obstacles") && p["cuboid_obstacles"].is_array();
    out.push_back(listed ? static_cast<long>(p["cuboid_obstacles"].size()) : -1);  // else the loader names the fault
  }
  return out;
}

json problem_doc(const SuiteSpec& s, const BenchOptions& o, std::size_t index) {
  json imp{{"format", s.format}, {"problems", fs::absolute(s.problems).string()}, {"index", index}};
  if (s.format == "mcvamp-maze")
    imp["scene"] = fs::absolute(s.scene).string();
  else
    imp["keep_orientation"] = o.keep_orientation || s.keep_orientation;
  json doc{{"import", imp}};
  if (!o.robot.empty()) {
    if (o.srdf.empty())
      doc["robot"] = o.robot;
    else
      doc["robot"] = {{"urdf", o.robot}, {"srdf", o.srdf}};
  }
  return doc;
}

// One unit of work: a problem (Panda suites: index in the file) or a task and seed (whole-body).
struct Item {
  std::size_t index = 0;   // record index: problem index, or seed number within the task
  std::size_t rank = 0;    // position among the selected problems / seeds (for --baseline-limit)
  int task = -1;           // whole-body: index into SuiteSpec::tasks
  std::uint64_t seed = 0;  // vcmp planners' seed
  long repeat = -1;        // Panda suites with --seeds N > 1: which of the N vcmp runs (the OMPL planners run at 0 only)
  long obstacles = -1;     // Panda suites: the problem's obstacle count from its file (-1: not known)
};

bool is_ompl(const std::string& planner) { return planner.rfind("ompl", 0) == 0; }

std::int64_t thread_cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000LL + t.tv_nsec;
}

json run_one(const std::string& planner, const Problem& p, const BenchOptions& o, const SuiteSpec& spec, std::size_t index,
             std::uint64_t seed) {
  json r{{"planner", planner}, {"index", index}, {"obstacles", p.environment ? p.environment->size() : 0}};
  planning::PlanResult res;
  auto space = p.space<>();
  const bool constrained = space->constrained();
  if (planner == "vcmp" || planner == "vcmp-one-stage") {
    auto s = p.settings;
    s.seed = seed;
    s.time_limit = o.timeout;
    s.max_iterations = 1'000'000'000;  // the timeout is the only limit, as for OMPL
    s.two_stage = planner == "vcmp";
    s.measure_cpu_time = true;
    planning::Planner<simd::Default> pl(p.space<>(), s);
    // cpu_time_ns: thread CPU time of the interval planning_time_ns times (as OMPL's, solve() only).
    // plan_call_cpu_ns: the whole plan() call, which also converts the float path to double rows
    // (a few hundred small allocations, ~12 us on the plane suite) and simplifies it if asked.
    const std::int64_t c0 = thread_cpu_ns();
    res = pl.plan(p.start, p.goal);
    r["plan_call_cpu_ns"] = thread_cpu_ns() - c0;
    r["cpu_time_ns"] = res.planning_cpu_ns;
#if defined(VCMP_HAVE_OMPL)
  } else if (is_ompl(planner)) {
    const OmplTuning t = ompl_tuning(spec.name, o.keep_orientation);
    baseline::OmplSettings s;
    s.timeout = o.baseline_timeout > 0 ? o.baseline_timeout : o.timeout;
    s.delta = o.ompl_delta > 0 ? o.ompl_delta : t.delta;
    s.range = o.ompl_range > 0 ? o.ompl_range : t.range;
    s.lambda = o.ompl_lambda > 0 ? o.ompl_lambda : t.lambda;
    s.bounded_sampling = !o.ompl_stock_sampler;
    s.truncated_interpolation = ompl_truncated(o, spec.name);
    s.our_projection = planner == "ompl-vcmp-projection";
    s.resolution = p.settings.resolution;
    s.tolerance = p.projection.tolerance;
    s.projection.tolerance = p.projection.tolerance;
    s.projection.max_iterations = p.projection.max_iterations;
    s.projection.max_step = p.projection.max_step;
    const ConstraintSet empty(p.model);
    baseline::OmplStats st;
    res = baseline::plan_ompl(*p.collision, p.constraints ? *p.constraints : empty, p.start, p.goal, s, &st);
    r["cpu_time_ns"] = st.cpu_time_ns;  // solve() only, the interval of planning_time_ns
    if (constrained)
      r["ompl_stats"] = {{"samples", st.samples},
                         {"sample_draws", st.sample_draws},
                         {"projections", st.projections},
                         {"projection_failures", st.projection_failures},
                         {"geodesics", st.geodesics},
                         {"geodesic_failures", st.geodesic_failures},
                         {"validity_checks", st.validity_checks},
                         {"invalid_states", st.invalid_states},
                         {"out_of_bounds", st.out_of_bounds}};
#endif
  } else {
    throw Error("--planners: unknown planner '" + planner + "'");
  }
  r["solved"] = res.solved();
  r["planning_time_ns"] = res.planning_time_ns;
  r["iterations"] = res.iterations;
  r["nodes"] = res.nodes;
  r["path_cost"] = res.cost;
  r["simplified_cost"] = res.simplified_cost;
  if (o.stats && !is_ompl(planner)) {
    json st = json::object();
    planning::for_each_counter(res.stats, [&](const char* name, long v) { st[name] = v; });
    r["stats"] = st;
  }
  if (!res.solved()) r["reason"] = res.reason;
  bool valid = false;
  if (res.solved()) {
    const auto& path = res.simplified.empty() ? res.path : res.simplified;
    // vcmp guarantees dense paths (every gap within the resolution, so constraints hold at every
    // interpolated point); OMPL's constraints are checked at its waypoints (its interpolation is
    // the manifold traversal at delta) and, for collisions, between them as well.
    const bool dense = constrained && !is_ompl(planner);
    const auto check = planning::check_path(*space, path, p.settings.resolution, dense, &p.start, &p.goal);
    valid = check.ok;
    r["worst_residual"] = check.worst_residual;
    if (!check.ok) r["invalid"] = check.message;
    if (!spec.tasks.empty()) {  // whole-body: quasi-static check (feet, CoM margin, loops, hands, collisions)
      const double res_check = dense ? p.settings.resolution : 1e30;
      const auto qs = whole_body::quasi_static_check(p, path, res_check);
      const double tol = p.projection.check_tolerance;
      r["quasi_static_ok"] = qs.ok(tol);
      if (qs.com_margin.present) r["com_margin"] = qs.com_margin.value;
      if (!qs.ok(tol)) {
        valid = false;
        if (!r.contains("invalid")) r["invalid"] = qs.text(tol);
      }
    }
    if (o.save_paths) r["path"] = path;
  }
  r["valid"] = valid;
  return r;
}

std::string command_output(const std::string& cmd) {
  std::string out;
  if (FILE* f = popen(cmd.c_str(), "r")) {
    char buf[256];
    while (fgets(buf, sizeof buf, f)) out += buf;
    pclose(f);
  }
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string a, b, c;
  in >> a >> b >> c;
  return a + " " + b + " " + c;
}

json machine_meta() {
  json m;
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[64];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  m["date"] = buf;
  std::string cpu = command_output("lscpu 2>/dev/null | sed -n 's/^Model name: *//p' | head -1");
  if (cpu.empty()) {
    std::ifstream info("/proc/cpuinfo");
    for (std::string line; std::getline(info, line);)
      if (line.rfind("model name", 0) == 0) {
        cpu = line.substr(line.find(':') + 2);
        break;
      }
  }
  m["cpu"] = cpu;
  const std::string mhz = command_output("lscpu 2>/dev/null | sed -n 's/^CPU max MHz: *//p' | head -1");
  if (!mhz.empty()) m["cpu_max_mhz"] = mhz;
  m["cores"] = std::thread::hardware_concurrency();
  m["lanes"] = simd::width<simd::Default>;
  m["load_average_start"] = load_average();
  return m;
}

int run(const BenchOptions& o) {
  const SuiteSpec spec = suite_spec(o);
  std::vector<std::string> planners;
  {
    std::stringstream ss(o.planners);
    std::string item;
    while (std::getline(ss, item, ',')) {
      static const std::set<std::string> known{"vcmp", "vcmp-one-stage", "ompl", "ompl-vcmp-projection"};
      if (!known.count(item)) throw Error("--planners: unknown planner '" + item + "' (vcmp, vcmp-one-stage, ompl, ompl-vcmp-projection)");
#if !defined(VCMP_HAVE_OMPL)
      if (is_ompl(item)) throw Error("--planners: this build has no OMPL baseline");
#endif
      planners.push_back(item);
    }
  }
  if (planners.empty()) throw Error("--planners: give at least one planner");
  if (o.threads < 1) throw Error("--threads must be at least 1");
  if (!(o.timeout > 0)) throw Error("--timeout must be positive");
  if (o.baseline_timeout < 0) throw Error("--baseline-timeout must be positive");
  if (o.ompl_delta < 0) throw Error("--ompl-delta must be positive");
  if (o.ompl_range < 0) throw Error("--ompl-range must be positive");
  if (!o.ompl_interpolation.empty() && o.ompl_interpolation != "stock" && o.ompl_interpolation != "truncated")
    throw Error("--ompl-interpolation '" + o.ompl_interpolation + "' is unknown (stock, truncated)");
  if (o.ompl_lambda != 0 && !(o.ompl_lambda > 1)) throw Error("--ompl-lambda must be greater than 1");
  if (o.baseline_limit < 0) throw Error("--baseline-limit must not be negative");
  if (o.baseline_seeds < 1) throw Error("--baseline-seeds must be at least 1");
  if (o.baseline_seeds > 1 && !spec.tasks.empty())
    throw Error("--baseline-seeds: whole-body suites run the OMPL planners once per seed already (use --seeds, --baseline-limit)");
  if (o.limit < 0) throw Error("--limit must not be negative");
  if (o.seeds == 0 || o.seeds < -1) throw Error("--seeds must be at least 1");
  if (o.order != "planner" && o.order != "problem") throw Error("--order '" + o.order + "' is unknown (planner, problem)");
  json extra_meta = json::object();
  for (const auto& kv : o.meta) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) throw Error("--meta '" + kv + "': expected KEY=VALUE");
    extra_meta[kv.substr(0, eq)] = kv.substr(eq + 1);
  }

  // Work items, and the problems of whole-body tasks (loaded once, shared read-only by the threads).
  std::vector<Item> items;
  std::vector<std::shared_ptr<const Problem>> task_problems;
  if (!spec.tasks.empty()) {
    const long seeds = o.seeds < 0 ? 30 : o.seeds;
    const long ntasks = static_cast<long>(spec.tasks.size());
    if (o.first < 0 || o.first >= ntasks)
      throw Error("--first " + std::to_string(o.first) + " is outside the " + std::to_string(ntasks) + " tasks of suite " + spec.name);
    const long end = o.limit > 0 ? std::min(ntasks, o.first + o.limit) : ntasks;
    task_problems.resize(spec.tasks.size());
    for (long t = o.first; t < end; ++t) {
      std::vector<std::string> sets = spec.tasks[t].settings;  // the suite's, then the command line's
      sets.insert(sets.end(), o.set.begin(), o.set.end());
      task_problems[t] = std::make_shared<const Problem>(load_problem(spec.tasks[t].file, sets));
      for (long k = 0; k < seeds; ++k)
        items.push_back(
            {static_cast<std::size_t>(k), static_cast<std::size_t>(k), static_cast<int>(t), o.seed + static_cast<std::uint64_t>(k)});
    }
  } else {
    const std::vector<long> obstacles = obstacle_counts(spec);
    const std::size_t total = obstacles.size();
    if (o.first < 0 || static_cast<std::size_t>(o.first) >= total)
      throw Error("--first " + std::to_string(o.first) + " is outside the " + std::to_string(total) + " problems of " + spec.problems);
    std::size_t end = total;
    if (o.limit > 0) end = std::min(total, static_cast<std::size_t>(o.first + o.limit));
    // Run k of problem i uses seed --seed + i + k * (problems in the file): run 0 is the seed a one-run
    // bench uses, and no two runs of the file share a seed.
    const long repeats = o.seeds < 0 ? 1 : o.seeds;
    for (std::size_t i = o.first; i < end; ++i)
      for (long k = 0; k < repeats; ++k)
        items.push_back({i, i - o.first, -1, o.seed + i + static_cast<std::uint64_t>(k) * total, repeats > 1 ? k : -1, obstacles[i]});
  }
  // The problems of a suite file share one parse of it and one robot model, as a program that plans
  // in many scenes loads its robot once (and no multi-megabyte parse runs between two timed plans).
  LoadCache cache;
  auto load_item = [&](const Item& it) -> std::shared_ptr<const Problem> {
    if (it.task >= 0) return task_problems[it.task];
    return std::make_shared<const Problem>(
        load_problem_string(problem_doc(spec, o, it.index).dump(), spec.problems, ".", o.set, o.reload ? nullptr : &cache));
  };
  // (item, planner) jobs; the OMPL planners only on the first --baseline-limit problems (or seeds).
  // --order planner (default): each planner runs over all problems in turn, in the --planners order, so
  // that a timed vcmp plan does not follow an OMPL run, whose memory traffic evicts the caches a
  // sub-millisecond plan then refills (docs/benchmarks.md, "Job order"). --order problem: every planner
  // on a problem, then the next.
  // With --baseline-seeds B > 1 each OMPL planner runs B times per problem (run k: repeat k), drawing on
  // from OMPL's one random generator.
  struct Job {
    std::size_t item;
    std::string planner;
    long baseline_run;  // OMPL planners with --baseline-seeds > 1: which run; else -1
  };
  std::vector<Job> jobs;
  auto add_jobs = [&](std::size_t i, const std::string& pl) {
    if (!is_ompl(pl)) return jobs.push_back({i, pl, -1});
    if (items[i].repeat > 0 || (o.baseline_limit > 0 && items[i].rank >= static_cast<std::size_t>(o.baseline_limit))) return;
    for (long k = 0; k < o.baseline_seeds; ++k) jobs.push_back({i, pl, o.baseline_seeds > 1 ? k : -1});
  };
  if (o.order == "planner") {
    for (const auto& pl : planners)
      for (std::size_t i = 0; i < items.size(); ++i) add_jobs(i, pl);
  } else {
    for (std::size_t i = 0; i < items.size(); ++i)
      for (const auto& pl : planners) add_jobs(i, pl);
  }

  fs::path dir = o.out.empty() ? fs::path("bench-" + spec.name) : fs::path(o.out);
  fs::create_directories(dir);
  std::ofstream results(dir / "results.jsonl");
  if (!results) throw Error("cannot write " + (dir / "results.jsonl").string());

  json meta = machine_meta();
#if defined(VCMP_HAVE_OMPL)
  baseline::seed_ompl(o.seed);  // before OMPL makes its first random generator
#endif
  // Warm-up (caches, OMPL's lazy initialization): one untimed run of each planner on the first problem;
  // with --order planner the first planner to run is warmed up last.
  try {
    const auto p = load_item(items.front());
    std::vector<std::string> warm = planners;
    if (o.order == "planner") std::reverse(warm.begin(), warm.end());
    for (const auto& pl : warm) {
      BenchOptions w = o;
      w.timeout = std::min(o.timeout, 1.0);
      w.baseline_timeout = std::min(o.baseline_timeout > 0 ? o.baseline_timeout : o.timeout, 1.0);
      run_one(pl, *p, w, spec, items.front().index, items.front().seed);
    }
  } catch (const Error&) {
  }

  std::mutex mu;
  std::atomic<std::size_t> next{0}, done{0};
  const bool tty = isatty(STDERR_FILENO);
  std::map<std::string, int> solved;
  auto worker = [&] {
    // A problem is immutable: the runs of one problem (planners, --seeds) share one load.
    const Item* loaded = nullptr;
    std::shared_ptr<const Problem> p;
    for (std::size_t k = next++; k < jobs.size(); k = next++) {
      const Item& it = items[jobs[k].item];
      const std::string& planner = jobs[k].planner;
      json r;
      try {
        if (!loaded || loaded->index != it.index || loaded->task != it.task) {
          loaded = nullptr;
          p = load_item(it);
          loaded = &it;
        }
        r = run_one(planner, *p, o, spec, it.index, it.seed);
      } catch (const Error& e) {  // start or goal invalid for this robot model: attempted, unsolved
        r = {{"planner", planner}, {"index", it.index},    {"obstacles", it.obstacles >= 0 ? json(it.obstacles) : json(nullptr)},
             {"solved", false},    {"valid", false},       {"planning_time_ns", 0},
             {"iterations", 0},    {"path_cost", nullptr}, {"simplified_cost", nullptr},
             {"reason", e.what()}};
      }
      r["suite"] = spec.name;
      if (it.task >= 0) r["task"] = spec.tasks[it.task].name;
      if (it.task >= 0 || !is_ompl(planner)) r["seed"] = it.seed;  // OMPL is seeded once per run (--seed)
      if (it.repeat >= 0 && !is_ompl(planner)) r["repeat"] = it.repeat;
      if (jobs[k].baseline_run >= 0) r["repeat"] = jobs[k].baseline_run;
      std::lock_guard<std::mutex> lock(mu);
      results << r.dump() << "\n" << std::flush;
      solved[planner] += r["solved"].get<bool>() && r["valid"].get<bool>();
      ++done;
      if (tty) {
        std::cerr << "\r[" << done << "/" << jobs.size() << "]";
        for (const auto& pl : planners) std::cerr << " " << pl << " " << solved[pl];
        std::cerr << "   " << std::flush;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < o.threads; ++t) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (tty) std::cerr << "\n";
  results.close();

  meta["load_average_end"] = load_average();
  meta["suite"] = spec.name;
  if (spec.tasks.empty())
    meta["problems"] = spec.problems;
  else {
    json tasks = json::array();
    for (const auto& t : spec.tasks) tasks.push_back(t.file);
    meta["problems"] = tasks;
    meta["seeds_per_task"] = o.seeds < 0 ? 30 : o.seeds;
  }
  if (spec.tasks.empty() && o.seeds > 1)
    meta["vcmp_seeds_per_problem"] =
        std::to_string(o.seeds) +
        " (run k of problem i: seed --seed + i + k * problems in the file; OMPL planners --baseline-seeds times per problem; "
        "speed-ups compare per-problem means over the successful runs)";
  meta["selection"] = "first " + std::to_string(o.first) + ", limit " + (o.limit > 0 ? std::to_string(o.limit) : std::string("none"));
  meta["robot"] = !spec.tasks.empty() ? "from the problem files" : o.robot.empty() ? "panda (built-in)" : o.robot;
  meta["planners"] = planners;
  meta["job_order"] = o.order == "planner" ? "each planner over all problems in turn (--order planner)"
                                           : "all planners on a problem, then the next problem (--order problem)";
  meta["problem_loading"] = o.reload ? "every problem afresh (--reload)" : "one parse per file, one robot model per run";
  meta["timeout_s"] = o.timeout;
  meta["threads"] = o.threads;
  meta["keep_orientation"] = o.keep_orientation || spec.keep_orientation;
  meta["base_seed"] = o.seed;
  if (std::any_of(planners.begin(), planners.end(), is_ompl)) {
    const OmplTuning t = ompl_tuning(spec.name, o.keep_orientation);
    meta["ompl_delta"] = o.ompl_delta > 0 ? o.ompl_delta : t.delta;
    meta["ompl_range"] = o.ompl_range > 0 ? o.ompl_range : t.range;
    meta["ompl_lambda"] = o.ompl_lambda > 0 ? o.ompl_lambda : t.lambda;
    meta["ompl_sampler"] = o.ompl_stock_sampler ? "OMPL ProjectedStateSampler (projected, clamped to the bounds)"
                                                : "projected and redrawn until inside the bounds";
    meta["ompl_interpolation"] =
        ompl_truncated(o, spec.name) ? "truncated at the range (state reached kept)" : "stock (whole geodesic, or nothing)";
    meta["ompl_timeout_s"] = o.baseline_timeout > 0 ? o.baseline_timeout : o.timeout;
    if (o.baseline_seeds > 1)
      meta["baseline_runs_per_problem"] = std::to_string(o.baseline_seeds) +
                                          " (each OMPL planner; OMPL seeded once per run with --seed; speed-ups use per-problem means "
                                          "over the successful runs)";
    if (o.baseline_limit > 0)
      meta["baseline_limit"] = std::string("OMPL planners ran on the first ") + std::to_string(o.baseline_limit) +
                               (spec.tasks.empty() ? " problems" : " seeds of each task") + " only";
  }
  if (!spec.tasks.empty() && !spec.tasks.front().settings.empty()) meta["suite_settings"] = spec.tasks.front().settings;
  if (!o.set.empty()) meta["settings"] = o.set;
  meta.update(extra_meta);
  std::ofstream(dir / "meta.json") << meta.dump(2) << "\n";

  std::string tools = VCMP_TOOLS_DIR;
  if (const char* e = std::getenv("VCMP_TOOLS_DIR"); e && *e) tools = e;
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string cmd = python + " '" + tools + "/bench_report.py' '" + dir.string() + "'";
  if (tools.empty() || std::system(cmd.c_str()) != 0)
    std::cerr << "vcmp: warning: report not written (tools/bench_report.py failed); results are in " << (dir / "results.jsonl") << "\n";
  std::ifstream report(dir / "report.md");
  if (report) std::cout << report.rdbuf();
  return 0;
}

const Register bench{
    {"bench", "Benchmark suites against OMPL: results.jsonl, summary.json, report.md, cdf.png/svg",
     [](CLI::App& app) -> std::function<int()> {
       auto o = std::make_shared<BenchOptions>();
       app.add_option("--suite", o->suite, "Suite: plane, maze, lp, lpo, pp, ppo, bimanual, humanoid");
       app.add_option("--problems", o->problems, "Problem file (instead of --suite)");
       app.add_option("--format", o->format, "mcvamp-plane, mcvamp-line or mcvamp-maze (with --problems)");
       app.add_option("--scene", o->scene, "Maze scene (mcvamp-maze)");
       app.add_option("--robot", o->robot, "Built-in robot or URDF (default: the built-in panda)");
       app.add_option("--srdf", o->srdf, "SRDF with --robot URDF");
       app.add_flag("--keep-orientation", o->keep_orientation, "plane/line: keep the file's orientation bounds");
       app.add_option("--limit", o->limit, "At most N problems (whole-body suites: N tasks)");
       app.add_option("--first", o->first, "Index of the first problem (whole-body suites: first task)");
       app.add_option("--seeds", o->seeds,
                      "Whole-body suites: seeds per task (default 30); other suites: vcmp runs per problem, each its own seed "
                      "(default 1; OMPL runs --baseline-seeds times per problem)");
       app.add_option("--baseline-limit", o->baseline_limit, "OMPL planners only on the first N problems (or seeds per task); 0: all")
           ->capture_default_str();
       app.add_option("--baseline-seeds", o->baseline_seeds,
                      "Panda suites: runs of each OMPL planner per problem (default 1; OMPL's one generator draws on)");
       app.add_option("--baseline-timeout", o->baseline_timeout, "Seconds per problem for the OMPL planners (default: --timeout)");
       app.add_option("--threads", o->threads, "Planner threads (one planner each)")->capture_default_str();
       app.add_option("--planners", o->planners, "vcmp, vcmp-one-stage, ompl, ompl-vcmp-projection")->capture_default_str();
       app.add_option("--timeout", o->timeout, "Seconds per problem and planner")->capture_default_str();
       app.add_option("--ompl-delta", o->ompl_delta, "OMPL ProjectedStateSpace delta (default: the suite's swept value)");
       app.add_option("--ompl-range", o->ompl_range, "OMPL RRTConnect range (default: the suite's swept value)");
       app.add_option("--ompl-lambda", o->ompl_lambda, "OMPL ProjectedStateSpace lambda (> 1; default: the suite's value)");
       app.add_option("--ompl-interpolation", o->ompl_interpolation,
                      "OMPL extension: stock (walk to the sample, all or nothing) or truncated (walk the range, keep the "
                      "state reached); default: truncated for bimanual/humanoid, stock otherwise");
       app.add_flag("--ompl-stock-sampler", o->ompl_stock_sampler,
                    "OMPL's own ProjectedStateSampler (clamps projected samples to the bounds, off the manifold)");
       app.add_option("--seed", o->seed, "Base seed (problem or seed i uses seed + i)")->capture_default_str();
       app.add_flag("--save-paths", o->save_paths, "Store every path in results.jsonl");
       app.add_flag("--reload", o->reload,
                    "Load every problem afresh (parse its file, load the robot) instead of once per run: the harness "
                    "of runs before commit 223a969, for comparing with their figures");
       app.add_option("--order", o->order,
                      "planner: each planner runs over all problems in turn (vcmp's plans follow vcmp runs, not OMPL's); "
                      "problem: all planners on each problem, then the next (the order before commit 4af77a3)")
           ->capture_default_str();
       app.add_flag("--stats", o->stats, "Store the vcmp planners' counters (PlannerStats) in results.jsonl as \"stats\"");
       app.add_option("-o,--out", o->out, "Output directory (default: bench-<suite>)");
       app.add_option("--set", o->set, "key=value planner setting overrides");
       app.add_option("--meta", o->meta, "KEY=VALUE written into meta.json (e.g. the commit)");
       return [o] { return run(*o); };
     }}};

}  // namespace
}  // namespace vcmp::cli
