// Collision checking of Panda (spherized, SRDF, self-collision on) at lane widths 16, 8, 1:
//   valid/<scene>/<configs>/<lanes>: ns per configuration (counter ns_per_config) for the empty
//     scene, 20 and 100 random small cubes, the McVAMP maze with the pen attached and the sphere cage;
//     configs "random" (uniform in the limits), "free" (collision-free only: nothing exits early) and,
//     for the maze, "near_problems" (the 200 maze start/goal configurations, perturbed by +-0.05 rad);
//     maze_pen_noself is the maze with the pen but without the robot's own link pairs, pen_noenv the pen
//     without obstacles (the split of the cost: valid/empty is FK + self-collision, maze_pen_noself
//     FK + environment + pen pairs, pen_noenv FK + self + pen pairs).
//   brute/<scene>/<configs>/<lanes>: the same verdict without the hierarchy (every sphere against every
//     obstacle, every sphere pair): the baseline the hierarchical checker is compared against.
//   fk/<lanes>: forward kinematics + all sphere centres; fk_only/<lanes>: body poses only (what the
//     checker itself computes before placing spheres on demand).
//   motion/<scene>/<lanes>: motion_valid of collision-free 1-rad edges at 64 checks per radian.
//   plan/plane/<configs>/<lanes>: the batches the planner checks on the 65 published plane problems
//     (recorded once per width by planning each problem with seed 1, simplify=false, through a space
//     that forwards to the problem's own): "as_planned" repeats each call as the planner made it
//     (valid() or all_valid(), with its early exit), "valid" calls valid() on every batch, "free" on the
//     batches whose lanes are all collision-free. Coherent lanes (points along one edge, perturbations
//     of one point) in small-cube scenes, unlike the random batches above.
#include <benchmark/benchmark.h>

#include <bit>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "vcmp/collision/checker.hpp"
#include "vcmp/io/problem.hpp"
#include "vcmp/io/robot_loader.hpp"
#include "vcmp/io/scene.hpp"
#include "vcmp/planning/planner.hpp"

namespace {

using namespace vcmp;

const std::string kShared = VCMP_SHARED_DIR;

std::shared_ptr<const Model> panda() {
  static const auto m =
      std::make_shared<const Model>(load_urdf(kShared + "/robots/panda/panda_spherized.urdf", kShared + "/robots/panda/panda.srdf"));
  return m;
}

Environment random_cubes(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(-0.8, 0.8), z(0.0, 1.0), h(0.01, 0.03);
  Environment env;
  for (int i = 0; i < n; ++i) {
    const double s = h(rng);
    env.add_cuboid("cube" + std::to_string(i), {x(rng), x(rng), z(rng)}, {s, s, s});
  }
  return env;
}

const CollisionModel& scene(const std::string& name) {
  static std::map<std::string, CollisionModel> cache;
  if (auto it = cache.find(name); it != cache.end()) return it->second;
  const auto m = panda();
  std::shared_ptr<const Environment> env;
  std::vector<Attachment> atts;
  if (name == "empty") env = std::make_shared<const Environment>();
  if (name == "cubes20") env = std::make_shared<const Environment>(random_cubes(20, 20));
  if (name == "cubes100") env = std::make_shared<const Environment>(random_cubes(100, 100));
  bool self = true;
  if (name == "maze_pen_noself") {
    self = false;
    const std::string f = kShared + "/benchmarks/mcvamp/maze_scene.json";
    env = std::make_shared<const Environment>(load_scene_file(f));
    atts = load_scene_attachments(f, *m);
  }
  if (name == "pen_noenv") {  // the pen attached, no obstacles: FK + self + pen pairs
    env = std::make_shared<const Environment>();
    atts = load_scene_attachments(kShared + "/benchmarks/mcvamp/maze_scene.json", *m);
  }
  if (name == "maze_pen") {
    const std::string f = kShared + "/benchmarks/mcvamp/maze_scene.json";
    env = std::make_shared<const Environment>(load_scene_file(f));
    atts = load_scene_attachments(f, *m);
  }
  if (name == "sphere_cage")
    env = std::make_shared<const Environment>(load_scene_file(kShared + "/benchmarks/mcvamp/embedded_scenes.json#panda_sphere_cage"));
  return cache.emplace(name, CollisionModel(m, env, atts, self)).first->second;
}

std::vector<double> random_q(const Model& m, std::mt19937& rng) {
  std::vector<double> q;
  for (const Dof& d : m.dofs) q.push_back(static_cast<float>(std::uniform_real_distribution<double>(d.lower + 1e-6, d.upper - 1e-6)(rng)));
  return q;
}

bool free_q(const CollisionModel& cm, const std::vector<double>& q) {
  static thread_local std::unique_ptr<CollisionScratch<float>> s;
  if (!s) s = std::make_unique<CollisionScratch<float>>(cm);
  const std::vector<float> f(q.begin(), q.end());
  return cm.all_valid(f.data(), *s);
}

// 1024 configurations of the given distribution.
std::vector<std::vector<double>> configs(const std::string& name, const std::string& dist) {
  const CollisionModel& cm = scene(name);
  const Model& m = cm.model();
  std::mt19937 rng(7);
  std::vector<std::vector<double>> out;
  if (dist == "near_problems") {
    std::ifstream in(kShared + "/benchmarks/mcvamp/maze_pen_problems.json");
    const auto probs = nlohmann::json::parse(in);
    std::vector<std::vector<double>> seeds;
    for (const auto& p : probs) {
      seeds.push_back(p["problem_start"].get<std::vector<double>>());
      seeds.push_back(p["problem_end"].get<std::vector<double>>());
    }
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    while (out.size() < 1024) {
      auto q = seeds[out.size() % seeds.size()];
      for (int j = 0; j < m.dof_count(); ++j) q[j] = static_cast<float>(std::clamp(q[j] + u(rng), m.dofs[j].lower, m.dofs[j].upper));
      out.push_back(q);
    }
    return out;
  }
  for (int tries = 0; out.size() < 1024 && tries < 2000000; ++tries) {
    auto q = random_q(m, rng);
    if (dist == "free" && !free_q(cm, q)) continue;
    out.push_back(q);
  }
  return out;
}

template <class V>
std::vector<std::vector<V>> pack(const std::vector<std::vector<double>>& qs) {
  constexpr int W = simd::width<V>;
  std::vector<std::vector<V>> out;
  for (std::size_t b = 0; b + W <= qs.size(); b += W) {
    std::vector<V> q(qs[0].size(), V(0.0f));
    for (std::size_t j = 0; j < q.size(); ++j)
      for (int i = 0; i < W; ++i) simd::set_lane(q[j], i, static_cast<float>(qs[b + i][j]));
    out.push_back(q);
  }
  return out;
}

template <class M>
M m_and(const M& a, const M& b) {
  if constexpr (std::is_same_v<M, bool>)
    return a && b;
  else
    return a & b;
}
template <class M>
M m_or(const M& a, const M& b) {
  if constexpr (std::is_same_v<M, bool>)
    return a || b;
  else
    return a | b;
}

// Baseline: the same verdict without bounding spheres or a BVH and without early exit.
template <class V>
struct Brute {
  const CollisionModel& cm;
  KinematicsData<V> kin;
  std::vector<V> x, y, z;
  explicit Brute(const CollisionModel& c) : cm(c), kin(c.model()) {
    const auto& R = c.packed_robot();
    x.resize(R.x.size());
    y.resize(R.x.size());
    z.resize(R.x.size());
  }
  simd::Mask<V> valid(const V* q) {
    using M = simd::Mask<V>;
    const auto& R = cm.packed_robot();
    const auto& E = cm.packed_environment();
    M ok = simd::mask_true<V>();
    for (int j : R.bounded) ok = m_and(ok, m_and(q[j] >= V(R.lower[j]), q[j] <= V(R.upper[j])));
    forward_kinematics(cm.model(), q, kin);
    for (const auto& L : R.links)
      for (int i = L.begin; i < L.end; ++i) {
        const auto c = apply(kin.body_pose[L.body], Vec3<V>{V(R.x[i]), V(R.y[i]), V(R.z[i])});
        x[i] = c.x, y[i] = c.y, z[i] = c.z;
      }
    M hit = simd::mask_false<V>();
    for (const auto& o : E.obstacles)
      for (std::size_t i = 0; i < R.x.size(); ++i) hit = m_or(hit, collision::ball_hits(o, x[i], y[i], z[i], R.r[i]));
    for (const auto* pairs : {&R.self_pairs, &R.attach_pairs})
      for (const auto& [a, b] : *pairs)
        for (int i = R.links[a].begin; i < R.links[a].end; ++i)
          for (int k = R.links[b].begin; k < R.links[b].end; ++k)
            hit = m_or(hit, collision::balls_overlap(x[i], y[i], z[i], x[k], y[k], z[k], R.r[i] + R.r[k]));
    return m_and(ok, simd::Mask<V>(!hit));
  }
};

template <class V>
void set_counters(benchmark::State& st) {
  st.SetItemsProcessed(st.iterations() * simd::width<V>);
  st.counters["ns_per_config"] = benchmark::Counter(static_cast<double>(st.iterations()) * simd::width<V> * 1e-9,
                                                    benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

template <class V>
void bm_valid(benchmark::State& st, std::string name, std::string dist) {
  const CollisionModel& cm = scene(name);
  CollisionScratch<V> s(cm);
  const auto qs = pack<V>(configs(name, dist));
  std::size_t i = 0, valid = 0;
  for (auto _ : st) {
    const auto m = cm.valid(qs[i].data(), s);
    valid += std::popcount(simd::bits<V>(m));
    benchmark::DoNotOptimize(valid);
    if (++i == qs.size()) i = 0;
  }
  set_counters<V>(st);
  st.counters["valid_fraction"] = static_cast<double>(valid) / (static_cast<double>(st.iterations()) * simd::width<V>);
}

template <class V>
void bm_brute(benchmark::State& st, std::string name, std::string dist) {
  const CollisionModel& cm = scene(name);
  Brute<V> b(cm);
  const auto qs = pack<V>(configs(name, dist));
  std::size_t i = 0, valid = 0;
  for (auto _ : st) {
    valid += std::popcount(simd::bits<V>(b.valid(qs[i].data())));
    benchmark::DoNotOptimize(valid);
    if (++i == qs.size()) i = 0;
  }
  set_counters<V>(st);
  st.counters["valid_fraction"] = static_cast<double>(valid) / (static_cast<double>(st.iterations()) * simd::width<V>);
}

// FK with the sphere centres (the part of a check that is kinematics), or body poses only.
template <class V>
void bm_fk(benchmark::State& st, bool spheres) {
  const Model& m = *panda();
  KinematicsData<V> d(m);
  const auto qs = pack<V>(configs("empty", "random"));
  std::size_t i = 0;
  for (auto _ : st) {
    forward_kinematics(m, qs[i].data(), d);
    if (spheres) sphere_centres(m, d);
    benchmark::DoNotOptimize(d.sx.data());
    benchmark::DoNotOptimize(d.body_pose.data());
    benchmark::ClobberMemory();
    if (++i == qs.size()) i = 0;
  }
  set_counters<V>(st);
}

// Collision-free edges of joint-space length 1 rad (checked densely at 1/1024 rad).
std::vector<std::pair<std::vector<float>, std::vector<float>>> free_edges(const std::string& name) {
  const CollisionModel& cm = scene(name);
  const Model& m = cm.model();
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 1);
  std::vector<std::pair<std::vector<float>, std::vector<float>>> out;
  CollisionScratch<float> s(cm);
  for (int tries = 0; out.size() < 32 && tries < 200000; ++tries) {
    const auto qa = random_q(m, rng);
    std::vector<double> dir(m.dof_count());
    double len = 0;
    for (double& v : dir) {
      v = n(rng);
      len += v * v;
    }
    len = std::sqrt(len);
    std::vector<float> a(qa.begin(), qa.end()), b(a.size());
    bool inside = true;
    for (int j = 0; j < m.dof_count(); ++j) {
      b[j] = static_cast<float>(qa[j] + dir[j] / len);
      inside = inside && b[j] > m.dofs[j].lower && b[j] < m.dofs[j].upper;
    }
    if (!inside || !cm.motion_valid(a.data(), b.data(), 1.0f / 1024, s, true)) continue;
    out.emplace_back(a, b);
  }
  return out;
}

template <class V>
void bm_motion(benchmark::State& st, std::string name) {
  const CollisionModel& cm = scene(name);
  CollisionScratch<V> s(cm);
  const auto edges = free_edges(name);
  std::size_t i = 0, ok = 0;
  for (auto _ : st) {
    ok += cm.motion_valid(edges[i].first.data(), edges[i].second.data(), 1.0f / 64, s);
    benchmark::DoNotOptimize(ok);
    if (++i == edges.size()) i = 0;
  }
  if (ok != static_cast<std::size_t>(st.iterations())) st.SkipWithError("a free edge was rejected");
  st.counters["edges"] = static_cast<double>(edges.size());
}

// A space that forwards to a problem's RobotSpace and records every batch it is asked to check.
template <class V>
struct Recorded {
  std::vector<std::vector<V>> q;
  std::vector<char> all;  // all_valid() (1) or valid() (0)
};
template <class V>
class RecordingSpace final : public planning::Space<V> {
 public:
  RecordingSpace(std::unique_ptr<planning::Space<V>> inner, Recorded<V>& rec) : in_(std::move(inner)), rec_(rec) {}
  int dof() const override { return in_->dof(); }
  std::string violation(const double* q) override { return in_->violation(q); }
  std::string invalidity(const double* q) override { return in_->invalidity(q); }
  std::string constraint_violation(const double* q) override { return in_->constraint_violation(q); }
  double residual(const double* q) override { return in_->residual(q); }
  double lower(int j) const override { return in_->lower(j); }
  double upper(int j) const override { return in_->upper(j); }
  bool constrained() const override { return in_->constrained(); }
  simd::Mask<V> valid(const V* q) override {
    record(q, 0);
    return in_->valid(q);
  }
  bool all_valid(const V* q) override {
    record(q, 1);
    return in_->all_valid(q);
  }
  simd::Mask<V> project(V* q, bool first_lane) override { return in_->project(q, first_lane); }
  simd::Mask<V> certainly_on_manifold(const V* q) override { return in_->certainly_on_manifold(q); }
  bool tangent_project(const float* q, float* d, int count) override { return in_->tangent_project(q, d, count); }
  int projection_iterations() const override { return in_->projection_iterations(); }
  std::unique_ptr<planning::Space<V>> clone() const override { return std::make_unique<RecordingSpace>(in_->clone(), rec_); }

 private:
  void record(const V* q, char all) {
    rec_.q.emplace_back(q, q + in_->dof());
    rec_.all.push_back(all);
  }
  std::unique_ptr<planning::Space<V>> in_;
  Recorded<V>& rec_;
};

// The plane problems (loaded as `vcmp bench --suite plane` loads them) and the batches the planner
// checks on each (seed 1, simplify=false).
struct PlaneBatches {
  std::vector<std::shared_ptr<const Problem>> problems;
  std::vector<int> problem;  // per batch
};
template <class V>
struct PlaneRecord {
  PlaneBatches meta;
  Recorded<V> rec;
};
template <class V>
const PlaneRecord<V>& plane_record() {
  static const PlaneRecord<V> out = [] {
    PlaneRecord<V> r;
    const std::string file = kShared + "/benchmarks/mcvamp/plane_problems_sample.json";
    std::ifstream in(file);
    const std::size_t n = nlohmann::json::parse(in).size();
    for (std::size_t i = 0; i < n; ++i) {
      const nlohmann::json doc{{"import", {{"format", "mcvamp-plane"}, {"problems", file}, {"index", i}, {"keep_orientation", false}}}};
      auto p = std::make_shared<const Problem>(load_problem_string(doc.dump(), file, ".", {"simplify=false"}));
      auto s = p->settings;
      s.seed = 1;
      s.time_limit = 10.0;
      planning::Planner<V> pl(std::make_unique<RecordingSpace<V>>(p->space<V>(), r.rec), s);
      pl.plan(p->start, p->goal);
      r.meta.problem.resize(r.rec.q.size(), static_cast<int>(r.meta.problems.size()));
      r.meta.problems.push_back(std::move(p));
    }
    return r;
  }();
  return out;
}

template <class V>
void bm_plane(benchmark::State& st, std::string mode) {
  const PlaneRecord<V>& R = plane_record<V>();
  std::vector<std::unique_ptr<CollisionScratch<V>>> scratch;
  for (const auto& p : R.meta.problems) scratch.push_back(std::make_unique<CollisionScratch<V>>(*p->collision));
  // (batch, all_valid) in recorded order.
  std::vector<std::pair<int, bool>> calls;
  for (std::size_t b = 0; b < R.rec.q.size(); ++b) {
    const CollisionModel& cm = *R.meta.problems[R.meta.problem[b]]->collision;
    if (mode == "as_planned") calls.emplace_back(static_cast<int>(b), R.rec.all[b] != 0);
    if (mode == "valid") calls.emplace_back(static_cast<int>(b), false);
    if (mode == "free" && simd::all(cm.valid(R.rec.q[b].data(), *scratch[R.meta.problem[b]])))
      calls.emplace_back(static_cast<int>(b), false);
  }
  std::size_t valid = 0, k = 0;
  for (auto _ : st) {
    const auto [b, all] = calls[k];
    const int p = R.meta.problem[b];
    const CollisionModel& cm = *R.meta.problems[p]->collision;
    if (all)
      valid += cm.all_valid(R.rec.q[b].data(), *scratch[p]);
    else
      valid += std::popcount(simd::bits<V>(cm.valid(R.rec.q[b].data(), *scratch[p])));
    benchmark::DoNotOptimize(valid);
    if (++k == calls.size()) k = 0;
  }
  set_counters<V>(st);
  st.counters["batches"] = static_cast<double>(calls.size());
  if (mode != "as_planned")
    st.counters["valid_fraction"] = static_cast<double>(valid) / (static_cast<double>(st.iterations()) * simd::width<V>);
}

// VCMP_BENCH_ITERATIONS=n: every benchmark runs exactly n iterations (callgrind counts independent of
// the machine's speed: the same batches in the same order).
benchmark::internal::Benchmark* fixed(benchmark::internal::Benchmark* b) {
  if (const char* n = std::getenv("VCMP_BENCH_ITERATIONS")) b->Iterations(std::atoll(n));
  return b;
}

template <class V>
void register_width(const std::string& w) {
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases{{"empty", {"random"}},
                                                                            {"cubes20", {"random", "free"}},
                                                                            {"cubes100", {"random", "free"}},
                                                                            {"maze_pen", {"random", "free", "near_problems"}},
                                                                            {"maze_pen_noself", {"free", "near_problems"}},
                                                                            {"pen_noenv", {"near_problems"}},
                                                                            {"sphere_cage", {"random", "free"}}};
  for (const auto& [name, dists] : cases)
    for (const auto& d : dists) {
      fixed(benchmark::RegisterBenchmark(("valid/" + name + "/" + d + "/" + w).c_str(), bm_valid<V>, name, d));
      fixed(benchmark::RegisterBenchmark(("brute/" + name + "/" + d + "/" + w).c_str(), bm_brute<V>, name, d));
    }
  fixed(benchmark::RegisterBenchmark(("fk/" + w).c_str(), bm_fk<V>, true));
  fixed(benchmark::RegisterBenchmark(("fk_only/" + w).c_str(), bm_fk<V>, false));
  for (const char* name : {"empty", "maze_pen", "sphere_cage"})
    fixed(benchmark::RegisterBenchmark(("motion/" + std::string(name) + "/" + w).c_str(), bm_motion<V>, std::string(name)));
  for (const char* mode : {"as_planned", "valid", "free"})
    fixed(benchmark::RegisterBenchmark(("plan/plane/" + std::string(mode) + "/" + w).c_str(), bm_plane<V>, std::string(mode)));
}

const bool registered = [] {
#if defined(__AVX512F__)
  register_width<simd::Lanes<16>>("16");
#endif
#if defined(__AVX2__)
  register_width<simd::Lanes<8>>("8");
#endif
  register_width<float>("1");
  return true;
}();

}  // namespace
