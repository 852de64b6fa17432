// Settings sweep driver for the whole-body tasks (built and run by tools/whole_body_sweep.py).
//
// For each task file, each seed and each repetition, every configuration (a list of "key=value"
// overrides) is planned in turn (interleaved, the order rotated per seed and repetition, so load
// drifts hit every configuration alike). Each plan is timed by wall clock and by thread CPU time
// (clock_gettime(CLOCK_THREAD_CPUTIME_ID) around Planner::plan). Repetition 0 plans with the
// settings as given and re-checks both paths (check_path dense + quasi_static_check, as vcmp bench);
// its wall time is plan()'s planning_time_ns (simplification excluded, as vcmp bench reports).
// Repetitions 1..R plan with simplify off, so their CPU time is the planning alone (the same
// search: simplification runs after it).
// One JSON line per plan on stdout.
//
//   whole_body_sweep --task FILE [--task FILE ...] --config NAME=k=v,k=v [--config ...]
//                    [--seeds N] [--first-seed S] [--reps R]
#include <time.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "vcmp/io/problem.hpp"
#include "vcmp/planning/planner.hpp"
#include "vcmp/whole_body/quasi_static.hpp"

namespace {

double thread_cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e9 * double(t.tv_sec) + double(t.tv_nsec);
}

struct Config {
  std::string name;
  std::vector<std::string> overrides;
};

Config parse_config(const std::string& arg) {
  Config c;
  const auto eq = arg.find('=');
  c.name = arg.substr(0, eq);
  if (eq == std::string::npos) return c;  // no overrides: the file's settings
  std::stringstream ss(arg.substr(eq + 1));
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) c.overrides.push_back(item);
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> tasks;
  std::vector<Config> configs;
  int seeds = 30, first_seed = 1, reps = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::cerr << a << ": missing value\n";
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--task")
      tasks.push_back(next());
    else if (a == "--config")
      configs.push_back(parse_config(next()));
    else if (a == "--seeds")
      seeds = std::stoi(next());
    else if (a == "--first-seed")
      first_seed = std::stoi(next());
    else if (a == "--reps")
      reps = std::stoi(next());
    else {
      std::cerr << "unknown argument " << a << "\n";
      return 2;
    }
  }
  if (tasks.empty() || configs.empty()) {
    std::cerr << "usage: whole_body_sweep --task FILE --config NAME=k=v,... [--seeds N] [--first-seed S] [--reps R]\n";
    return 2;
  }
  using nlohmann::json;
  try {
    for (const auto& file : tasks) {
      std::vector<vcmp::Problem> problems;
      for (const auto& c : configs) problems.push_back(vcmp::load_problem(file, c.overrides));
      const std::size_t nc = configs.size();
      for (int k = 0; k < seeds; ++k) {
        const int seed = first_seed + k;
        for (int r = 0; r <= reps; ++r) {  // r = 0: checked run (simplify as set), r >= 1: timed runs (no simplification)
          for (std::size_t j = 0; j < nc; ++j) {
            const std::size_t ci = (j + std::size_t(k) + std::size_t(r)) % nc;
            const auto& p = problems[ci];
            auto s = p.settings;
            s.seed = std::uint64_t(seed);
            s.max_iterations = 1'000'000'000;
            s.time_limit = 10;
            if (r > 0) s.simplify = false;
            vcmp::planning::Planner<vcmp::simd::Default> pl(p.space<>(), s);
            const double c0 = thread_cpu_ns();
            auto res = pl.plan(p.start, p.goal);
            const double c1 = thread_cpu_ns();
            json out{{"task", file.substr(file.find_last_of('/') + 1)},
                     {"config", configs[ci].name},
                     {"seed", seed},
                     {"rep", r},
                     {"solved", res.solved()},
                     {"wall_ms", 1e-6 * double(res.planning_time_ns)},
                     {"simplify_ms", 1e-6 * double(res.simplify_time_ns)},
                     {"cpu_ms", 1e-6 * (c1 - c0)},
                     {"iterations", res.iterations},
                     {"nodes", res.nodes},
                     {"cost", res.simplified_cost}};
            if (r == 0) {
              bool valid = false;
              if (res.solved()) {
                const auto& path = res.simplified.empty() ? res.path : res.simplified;
                auto space = p.space<>();
                const auto check = vcmp::planning::check_path(*space, path, p.settings.resolution, true, &p.start, &p.goal);
                const auto raw = vcmp::planning::check_path(*space, res.path, p.settings.resolution, true, &p.start, &p.goal);
                const auto qs = vcmp::whole_body::quasi_static_check(p, path, p.settings.resolution);
                const auto qr = vcmp::whole_body::quasi_static_check(p, res.path, p.settings.resolution);
                valid = check.ok && raw.ok && qs.ok(p.projection.check_tolerance) && qr.ok(p.projection.check_tolerance);
                if (!check.ok) out["invalid"] = check.message;
                if (!raw.ok) out["invalid"] = raw.message;
              }
              out["valid"] = valid;
            }
            std::cout << out.dump() << "\n" << std::flush;
          }
        }
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "whole_body_sweep: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
