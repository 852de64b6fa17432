#include "vcmp/planning/planner.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <ctime>
#include <limits>
#include <type_traits>

#include "vcmp/planning/nearest.hpp"
#include "vcmp/robot/model.hpp"

namespace vcmp::planning {

namespace {
[[noreturn]] void bad_setting(const std::string& key, const std::string& why) { throw Error("planner setting '" + key + "' " + why); }
bool positive(double v) { return std::isfinite(v) && v > 0; }
/// A joint limit in float, rounded toward the inside of the range (a sample never lands past the
/// double-precision limit).
float inward(double limit, bool upper) {
  float f = static_cast<float>(limit);
  if (upper ? f > limit : f < limit)
    f = std::nextafter(f, upper ? -std::numeric_limits<float>::infinity() : std::numeric_limits<float>::infinity());
  return f;
}
/// The first batch of points along a constrained edge is placed at most this fraction of the
/// resolution apart when the lanes allow it (spare lanes cost nothing; after projection the gaps
/// then rarely exceed the resolution, so no bisection round is needed).
constexpr double kEdgeSpacing = 0.5;
/// s + d * d, rounded once where the hardware has fused multiply-add: dist and the batched distances
/// (batch_steps, batch_distances) then agree bit for bit with every compiler.
template <class T>
T add_square(const T& s, const T& d) {
#if defined(__FMA__)
  if constexpr (std::is_same_v<T, float>)
    return std::fma(d, d, s);
  else
    return simd::fma(d, d, s);
#else
  return s + d * d;
#endif
}
std::int64_t thread_cpu_ns() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000LL + t.tv_nsec;
}
}  // namespace

void PlannerSettings::check() const {
  if (!positive(range)) bad_setting("range", "must be a positive number");
  if (!positive(resolution)) bad_setting("resolution", "must be a positive number");
  if (resolution > range)
    bad_setting("resolution", "(" + std::to_string(resolution) + ") must not exceed 'range' (" + std::to_string(range) + ")");
  if (max_iterations < 1) bad_setting("max_iterations", "must be at least 1");
  if (!positive(time_limit)) bad_setting("time_limit", "must be a positive number of seconds");
  if (!(std::isfinite(perturbation) && perturbation >= 0)) bad_setting("perturbation", "must be >= 0");
  if (!(std::isfinite(spacing_factor) && spacing_factor >= 1)) bad_setting("spacing_factor", "must be >= 1");
  if (!(refine_ratio >= 0.5 && refine_ratio < 1)) bad_setting("refine_ratio", "must be in [0.5, 1)");
  if (max_edge_points < 2) bad_setting("max_edge_points", "must be at least 2");
  if (!positive(domain_radius)) bad_setting("domain_radius", "must be a positive number");
  if (!(std::isfinite(domain_alpha) && domain_alpha >= 0 && domain_alpha < 1)) bad_setting("domain_alpha", "must be in [0, 1)");
  if (simplify_attempts < 0) bad_setting("simplify_attempts", "must be >= 0");
  if (partial_min_points < 1) bad_setting("partial_min_points", "must be at least 1");
  if (edge_attempts < 1) bad_setting("edge_attempts", "must be at least 1");
  if (candidate_iterations < 0) bad_setting("candidate_iterations", "must be >= 0");
  if (sample_steps < 1) bad_setting("sample_steps", "must be at least 1");
  if (projected_samples && dynamic_domain)
    bad_setting("projected_samples", "cannot be combined with 'dynamic_domain' (a projected sample is not redrawn)");
}

const char* to_string(Status s) {
  switch (s) {
    case Status::Solved:
      return "solved";
    case Status::IterationLimit:
      return "iteration limit";
    case Status::TimeLimit:
      return "time limit";
    case Status::StartInvalid:
      return "start invalid";
    case Status::GoalInvalid:
      return "goal invalid";
  }
  return "?";
}

double path_cost(const std::vector<std::vector<double>>& path) {
  double c = 0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    double s = 0;
    for (std::size_t j = 0; j < path[i].size(); ++j) s += (path[i][j] - path[i - 1][j]) * (path[i][j] - path[i - 1][j]);
    c += std::sqrt(s);
  }
  return c;
}

PathCheck check_path(PointChecker& space, const std::vector<std::vector<double>>& path, double resolution, bool require_dense,
                     const std::vector<double>* start, const std::vector<double>* goal) {
  PathCheck r;
  auto fail = [&](std::string m) {
    if (r.ok) r.message = std::move(m);
    r.ok = false;
  };
  const std::size_t n = static_cast<std::size_t>(space.dof());
  if (path.empty()) {
    fail("path is empty");
    return r;
  }
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (path[i].size() != n) {
      fail("waypoint " + std::to_string(i) + " has " + std::to_string(path[i].size()) + " values, expected " + std::to_string(n));
      return r;
    }
  }
  auto endpoint = [&](const std::vector<double>& want, const std::vector<double>& got, const char* what) {
    if (want.size() != n) return;
    double d = 0;
    for (std::size_t j = 0; j < n; ++j) d = std::max(d, std::abs(want[j] - got[j]));
    if (d > resolution) fail(std::string("path does not ") + what + " (max coordinate difference " + std::to_string(d) + ")");
  };
  if (start) endpoint(*start, path.front(), "begin at the start");
  if (goal) endpoint(*goal, path.back(), "end at the goal");
  std::vector<double> x(n);
  for (std::size_t i = 0; i < path.size(); ++i) {
    r.worst_residual = std::max(r.worst_residual, space.residual(path[i].data()));
    if (auto v = space.violation(path[i].data()); !v.empty()) fail("waypoint " + std::to_string(i) + ": " + v);
    if (i == 0) continue;
    double g = 0;
    for (std::size_t j = 0; j < n; ++j) g += (path[i][j] - path[i - 1][j]) * (path[i][j] - path[i - 1][j]);
    g = std::sqrt(g);
    r.largest_gap = std::max(r.largest_gap, g);
    if (require_dense && g > resolution * (1 + 1e-6))
      fail("gap between waypoints " + std::to_string(i - 1) + " and " + std::to_string(i) + " is " + std::to_string(g) +
           ", more than the resolution " + std::to_string(resolution));
    const int m = static_cast<int>(std::ceil(g / resolution - 1e-9));
    for (int k = 1; k < m; ++k) {
      const double t = static_cast<double>(k) / m;
      for (std::size_t j = 0; j < n; ++j) x[j] = path[i - 1][j] + t * (path[i][j] - path[i - 1][j]);
      if (auto v = space.invalidity(x.data()); !v.empty())
        fail("point interpolated between waypoints " + std::to_string(i - 1) + " and " + std::to_string(i) + " (t = " + std::to_string(t) +
             "): " + v);
    }
  }
  return r;
}

// ---- tree ---------------------------------------------------------------------------------
template <class V>
void Planner<V>::Tree::clear(int d) {
  dof = d;
  q.clear();
  soa.clear();
  parent.clear();
  edge_begin.clear();
  edge_end.clear();
  edge.clear();
  radius.clear();
}

template <class V>
int Planner<V>::Tree::add(const float* x, int par, const std::vector<float>& dense, float r) {
  const int i = size();
  if (i % W == 0) soa.resize(soa.size() + static_cast<std::size_t>(dof) * W, 1e15f);
  const std::size_t block = static_cast<std::size_t>(i / W) * dof * W;
  for (int j = 0; j < dof; ++j) {
    q.push_back(x[j]);
    soa[block + static_cast<std::size_t>(j) * W + i % W] = x[j];
  }
  parent.push_back(par);
  edge_begin.push_back(edge.size());
  edge.insert(edge.end(), dense.begin(), dense.end());
  edge_end.push_back(edge.size());
  radius.push_back(r);
  return i;
}

template <class V>
int Planner<V>::Tree::nearest(const float* x, float* d2out) const {
  return nearest_in_blocks<V>(soa.data(), size(), dof, x, d2out);
}

// ---- planner ------------------------------------------------------------------------------
template <class V>
Planner<V>::Planner(std::unique_ptr<Space<V>> space, PlannerSettings settings) : space_(std::move(space)), s_(settings) {
  if (!space_) throw Error("planner: no space");
  s_.check();
  dof_ = space_->dof();
  batch_.resize(dof_);
  scratch_.resize(static_cast<std::size_t>(dof_) * W);
  lo_.resize(dof_), hi_.resize(dof_);
  for (int j = 0; j < dof_; ++j) lo_[j] = inward(space_->lower(j), false), hi_[j] = inward(space_->upper(j), true);
  // Room for a typical plan, so that a planner made for one query does not grow its vectors a step
  // at a time during it (on the Panda suites that was about 300 allocations per plan).
  const std::size_t d = static_cast<std::size_t>(dof_);
  for (Tree& t : trees_) {
    t.q.reserve(kReservedNodes * d);
    t.soa.reserve(kReservedNodes * d);
    t.parent.reserve(kReservedNodes);
    t.edge_begin.reserve(kReservedNodes);
    t.edge_end.reserve(kReservedNodes);
    t.radius.reserve(kReservedNodes);
    t.edge.reserve(kReservedNodes * 16 * d);
  }
  for (auto* v : {&pts_, &dense_}) v->reserve(kReservedPoints * d);
  for (auto* v : {&order_, &next_order_, &gaps_}) v->reserve(kReservedPoints);
  for (auto* v : {&seg_, &next_seg_, &halves_}) v->reserve(kReservedPoints);
}

template <class V>
float Planner<V>::dist(const float* a, const float* b) const {
  float s = 0;
  for (int j = 0; j < dof_; ++j) s = add_square(s, a[j] - b[j]);
  return std::sqrt(s);
}

template <class V>
void Planner<V>::batch_steps(const float* prev, float* out) {
  alignas(64) float col[W + 1];
  V acc(0.0f);
  for (int j = 0; j < dof_; ++j) {
    col[0] = prev[j];
    simd::store(col + 1, batch_[j]);
    const V d = simd::load<V>(col) - batch_[j];
    acc = add_square(acc, d);
  }
  simd::store(out, simd::sqrt(acc));
}

template <class V>
void Planner<V>::batch_distances(const float* p, float* out) {
  V acc(0.0f);
  for (int j = 0; j < dof_; ++j) {
    const V d = V(p[j]) - batch_[j];
    acc = add_square(acc, d);
  }
  simd::store(out, simd::sqrt(acc));
}

template <class V>
void Planner<V>::load_batch(const float* pts, int n) {
  for (int j = 0; j < dof_; ++j) {
    float* col = scratch_.data() + static_cast<std::size_t>(j) * W;
    for (int l = 0; l < W; ++l) col[l] = pts[static_cast<std::size_t>(std::min(l, n - 1)) * dof_ + j];
    batch_[j] = simd::load<V>(col);
  }
}

template <class V>
void Planner<V>::store_batch(float* pts, int n) const {
  alignas(64) float col[W];
  for (int j = 0; j < dof_; ++j) {
    simd::store(col, batch_[j]);
    for (int l = 0; l < n; ++l) pts[static_cast<std::size_t>(l) * dof_ + j] = col[l];
  }
}

template <class V>
std::uint32_t Planner<V>::check_valid(const float* pts, int n) {
  load_batch(pts, n);
  ++st_.validity_batches;
  const std::uint32_t lanes = n >= 32 ? ~0u : ((1u << n) - 1u);
  return simd::bits<V>(space_->valid(batch_.data())) & lanes;
}

template <class V>
bool Planner<V>::all_valid(const float* pts, int n) {
  load_batch(pts, n);  // lanes past n repeat the last point
  ++st_.validity_batches;
  return space_->all_valid(batch_.data());
}

template <class V>
std::uint32_t Planner<V>::check_valid_projected(int n) {
  ++st_.validity_batches;
  const std::uint32_t lanes = n >= 32 ? ~0u : ((1u << n) - 1u);
  return simd::bits<V>(space_->valid(batch_.data())) & lanes;
}

template <class V>
bool Planner<V>::all_valid_projected() {
  ++st_.validity_batches;
  return space_->all_valid(batch_.data());
}

template <class V>
std::uint32_t Planner<V>::project_points(float* pts, int n, bool first_lane, int extra) {
  load_batch(pts, n);
  ++st_.projections;
  const std::uint32_t lanes = n >= 32 ? ~0u : ((1u << n) - 1u);
  std::uint32_t ok = simd::bits<V>(space_->project(batch_.data(), first_lane)) & lanes;
  st_.projection_iterations += space_->projection_iterations();
  // Space::project leaves converged lanes where they are, so a first-lane call on the same batch
  // runs one more iteration: the other lanes take a step and those that then hold count too.
  for (int k = 0; first_lane && ok && ok != lanes && k < extra; ++k, ++st_.projections) {
    ok |= simd::bits<V>(space_->project(batch_.data(), true)) & lanes;
    st_.projection_iterations += space_->projection_iterations();
  }
  store_batch(pts, n);
  return ok;
}

template <class V>
bool Planner<V>::make_edge(const float* a, const float* b, bool project_end, std::vector<float>& out, bool partial, double length_limit) {
  out.clear();
  truncated_ = false;
  ++st_.edges;
  const int n = dof_;
  const double L = dist(a, b);
  const double res = s_.resolution;
  auto full = [](int k) { return k >= 32 ? ~0u : ((1u << k) - 1u); };
  // a + t (b - a) in float can round one ulp past b: interpolated points are clamped to the
  // limits rounded inward (a projection that takes no step does not clamp them).
  auto lerp = [&](int j, float t) { return std::clamp(a[j] + t * (b[j] - a[j]), lo_[j], hi_[j]); };
  if (!space_->constrained()) {
    const int m = std::max(1, static_cast<int>(std::ceil(L / res - 1e-6)));
    if (m > s_.max_edge_points) return ++st_.edge_fail_size, false;
    const int checked = project_end ? m : m - 1;  // points 1..checked need a validity check
    out.resize(static_cast<std::size_t>(m) * n);
    for (int i = 1; i <= m; ++i) {
      const float t = static_cast<float>(i) / m;
      for (int j = 0; j < n; ++j) out[static_cast<std::size_t>(i - 1) * n + j] = i == m ? b[j] : lerp(j, t);
    }
    // Coarse to fine: batch r holds points r, r + stride, ... spread over the whole edge.
    const int stride = (checked + W - 1) / W;
    pts_.resize(static_cast<std::size_t>(W) * n);
    for (int r = 0; r < stride; ++r) {
      int k = 0;
      for (int i = r; i < checked; i += stride, ++k)
        std::copy_n(out.data() + static_cast<std::size_t>(i) * n, n, pts_.data() + static_cast<std::size_t>(k) * n);
      if (k && !all_valid(pts_.data(), k)) return ++st_.edge_fail_collision, false;
    }
    return true;
  }
  if (L <= res && !project_end) {
    out.assign(b, b + n);
    return true;
  }
  // Stage 2: points along the edge, projected at once.
  int placed = project_end ? W : std::min(W, static_cast<int>(std::ceil(L / (kEdgeSpacing * res))) - 1);
  placed = std::max(placed, 1);
  const int segments = project_end ? placed : placed + 1;
  pts_.resize(static_cast<std::size_t>(placed + (project_end ? 1 : 2)) * n);
  {
    float* w = pts_.data();
    const float *lo = lo_.data(), *hi = hi_.data();
    std::copy_n(a, n, w);
    for (int i = 1; i <= placed; ++i) {
      const float t = static_cast<float>(i) / segments;
      float* row = w + static_cast<std::size_t>(i) * n;
      for (int j = 0; j < n; ++j) row[j] = std::clamp(a[j] + t * (b[j] - a[j]), lo[j], hi[j]);  // lerp(j, t)
    }
    if (!project_end) std::copy_n(b, n, w + static_cast<std::size_t>(placed + 1) * n);
  }
  float* p1 = pts_.data() + n;
  const std::uint32_t conv = project_points(p1, placed, false);
  if (!partial && conv != full(placed)) return ++st_.edge_fail_project, false;
  // Refinement only adds points between these, so their polyline's length can only grow. The
  // margin covers float rounding of the sums.
  const bool bounded = !partial && std::isfinite(length_limit);
  const double give_up = length_limit * (1 + 1e-5);
  // seg_[i - 1]: the distance between rows i - 1 and i of pts_ (the first `placed` from the batch).
  const int rows = static_cast<int>(pts_.size()) / n;
  seg_.resize(static_cast<std::size_t>(std::max(W, rows - 1)));
  batch_steps(a, seg_.data());
  if (!project_end)
    seg_[placed] = dist(pts_.data() + static_cast<std::size_t>(placed) * n, pts_.data() + static_cast<std::size_t>(placed + 1) * n);
  seg_.resize(rows - 1);
  double polyline = 0;
  if (bounded) {
    for (int i = 1; i < rows; ++i) polyline += seg_[i - 1];
    if (polyline > give_up) return false;
  }
  if (!partial && !all_valid_projected()) return ++st_.edge_fail_collision, false;
  const std::uint32_t good = partial ? conv & check_valid_projected(placed) : full(placed);
  if (good != full(placed)) {
    // Keep the valid prefix: the edge ends at the last point before the first failure.
    const int keep = std::countr_one(good);
    if (keep < s_.partial_min_points) return ++st_.edge_fail_collision, false;
    pts_.resize(static_cast<std::size_t>(keep + 1) * n);
    seg_.resize(keep);
    truncated_ = true;
  }
  const int count = static_cast<int>(pts_.size()) / n;
  const double allowed = s_.spacing_factor * L / segments;
  for (int i = 1; i < count; ++i)
    if (seg_[i - 1] > allowed) return ++st_.edge_fail_spacing, false;
  // Refinement: bisect every gap above the resolution, a batch of gaps at a time.
  order_.resize(count);
  for (int i = 0; i < count; ++i) order_[i] = i;
  std::vector<int>& gaps = gaps_;
  for (;;) {
    gaps.clear();
    for (std::size_t k = 0; k + 1 < order_.size(); ++k)
      if (seg_[k] > res) gaps.push_back(static_cast<int>(k));  // seg_[k] = dist(order_[k], order_[k + 1])
    if (gaps.empty()) break;
    if (order_.size() + gaps.size() > static_cast<std::size_t>(s_.max_edge_points)) return ++st_.edge_fail_size, false;
    const int first_new = static_cast<int>(pts_.size()) / n;
    mids_.resize(static_cast<std::size_t>(W) * n);
    halves_.resize(2 * gaps.size());
    for (std::size_t g0 = 0; g0 < gaps.size(); g0 += W) {
      const int k = static_cast<int>(std::min<std::size_t>(W, gaps.size() - g0));
      for (int l = 0; l < k; ++l) {
        const float* u = pts_.data() + static_cast<std::size_t>(order_[gaps[g0 + l]]) * n;
        const float* v = pts_.data() + static_cast<std::size_t>(order_[gaps[g0 + l] + 1]) * n;
        for (int j = 0; j < n; ++j) mids_[static_cast<std::size_t>(l) * n + j] = 0.5f * (u[j] + v[j]);
      }
      if (project_points(mids_.data(), k, false) != full(k)) return ++st_.edge_fail_refine_project, false;
      for (int l = 0; l < k; ++l) {
        const float* u = pts_.data() + static_cast<std::size_t>(order_[gaps[g0 + l]]) * n;
        const float* v = pts_.data() + static_cast<std::size_t>(order_[gaps[g0 + l] + 1]) * n;
        const float* mpt = mids_.data() + static_cast<std::size_t>(l) * n;
        const float lim = static_cast<float>(s_.refine_ratio) * seg_[gaps[g0 + l]];
        const float du = dist(u, mpt), dv = dist(mpt, v);
        if (du > lim || dv > lim) return ++st_.edge_fail_refine_ratio, false;
        halves_[2 * (g0 + l)] = du, halves_[2 * (g0 + l) + 1] = dv;
        if (bounded) polyline += static_cast<double>(du) + dv - seg_[gaps[g0 + l]];
      }
      if (bounded && polyline > give_up) return false;
      if (!all_valid_projected()) return ++st_.edge_fail_refine_collision, false;
      pts_.insert(pts_.end(), mids_.begin(), mids_.begin() + static_cast<std::ptrdiff_t>(k) * n);
    }
    next_order_.clear();
    next_seg_.clear();
    std::size_t gi = 0;
    for (std::size_t k = 0; k < order_.size(); ++k) {
      next_order_.push_back(order_[k]);
      if (gi < gaps.size() && gaps[gi] == static_cast<int>(k)) {
        next_order_.push_back(first_new + static_cast<int>(gi));
        next_seg_.push_back(halves_[2 * gi]);
        next_seg_.push_back(halves_[2 * gi + 1]);
        ++gi;
      } else if (k + 1 < order_.size()) {
        next_seg_.push_back(seg_[k]);
      }
    }
    order_.swap(next_order_);
    seg_.swap(next_seg_);
  }
  out.reserve((order_.size() - 1) * n);
  for (std::size_t k = 1; k < order_.size(); ++k) {
    const float* p = pts_.data() + static_cast<std::size_t>(order_[k]) * n;
    out.insert(out.end(), p, p + n);
  }
  return true;
}

template <class V>
std::uint32_t Planner<V>::probe_edges(const float* a, const float* cands, std::uint32_t lanes, int limit) {
  int k = 0;
  probe_lane_.clear();
  for (int l = 0; l < W && k < limit; ++l)
    if ((lanes >> l) & 1u) probe_lane_.push_back(l), ++k;
  if (k <= 1) return k ? 1u << probe_lane_[0] : 0u;
  ++st_.edge_probe_batches;
  const int n = dof_, m = W / k;  // probe points per candidate edge, at t = 1/(m+1) ... m/(m+1)
  probe_.resize(static_cast<std::size_t>(W) * n);
  int row = 0;
  for (int l : probe_lane_) {
    const float* b = cands + static_cast<std::size_t>(l) * n;
    for (int i = 1; i <= m; ++i, ++row) {
      const float t = static_cast<float>(i) / static_cast<float>(m + 1);
      for (int j = 0; j < n; ++j) probe_[static_cast<std::size_t>(row) * n + j] = std::clamp(a[j] + t * (b[j] - a[j]), lo_[j], hi_[j]);
    }
  }
  const std::uint32_t converged = project_points(probe_.data(), row, false);
  const std::uint32_t held = converged & check_valid_projected(row);
  std::uint32_t out = 0;
  for (int q = 0; q < k; ++q) {
    const std::uint32_t mine = ((1u << m) - 1u) << (q * m);
    if ((held & mine) == mine)
      out |= 1u << probe_lane_[q];
    else
      ++st_.edge_probe_rejects;
  }
  return out;
}

template <class V>
void Planner<V>::draw_uniform(float* x) {
  for (int j = 0; j < dof_; ++j) x[j] = std::clamp(static_cast<float>(rng_.uniform(space_->lower(j), space_->upper(j))), lo_[j], hi_[j]);
}

template <class V>
void Planner<V>::draw_sample_batch() {
  const int n = dof_;
  samples_.resize(static_cast<std::size_t>(W) * n);
  for (int l = 0; l < W; ++l) draw_uniform(samples_.data() + static_cast<std::size_t>(l) * n);
  ++st_.sample_batches;
  // First-lane mode and one more iteration (as the stage-1 candidates): most uniform samples lie
  // far from the manifold, and waiting for all lanes would cost the slowest lane's iterations.
  const std::uint32_t conv = project_points(samples_.data(), W, true, 1);
  st_.samples_converged += std::popcount(conv);
  // Only the converged samples are collision-checked, gathered into one batch. The check is needed:
  // extend() joins an on-manifold target within range by an edge that ends at it unchecked.
  samples_ok_ = 0;
  if (conv) {
    sample_rows_.resize(static_cast<std::size_t>(W) * n);
    int k = 0;
    for (std::uint32_t m = conv; m; m &= m - 1, ++k)
      std::copy_n(samples_.data() + static_cast<std::size_t>(std::countr_zero(m)) * n, n,
                  sample_rows_.data() + static_cast<std::size_t>(k) * n);
    const std::uint32_t bits = check_valid(sample_rows_.data(), k);
    k = 0;
    for (std::uint32_t m = conv; m; m &= m - 1, ++k)
      if ((bits >> k) & 1u) samples_ok_ |= 1u << std::countr_zero(m);
  }
  st_.samples_valid += std::popcount(samples_ok_);
  samples_used_ = 0;
}

template <class V>
typename Planner<V>::Extend Planner<V>::extend(Tree& t, const float* target, bool on_manifold, int& added) {
  const int n = dof_;
  ++st_.extends;
  float d2 = 0;
  const int near = t.nearest(target, &d2);
  const float d = std::sqrt(d2);
  const float* nq = t.node(near);
  added = near;
  if (on_manifold && d <= 1e-6f) return Extend::Reached;
  if (d <= 1e-9f) return Extend::Trapped;
  const bool reach = on_manifold && d <= s_.range;
  const float step = static_cast<float>(std::min<double>(s_.range, d));
  std::vector<float>& steer = cand_;
  steer.assign(static_cast<std::size_t>(W + 1) * n, 0.0f);
  for (int j = 0; j < n; ++j) steer[j] = nq[j] + (target[j] - nq[j]) * (step / d);
  const float* p = nullptr;
  bool ok = false;
  if (reach) {
    p = target;
    ok = make_edge(nq, p, false, dense_, s_.partial_extend);
  } else if (!space_->constrained()) {
    ok = make_edge(nq, steer.data(), true, dense_);
    p = steer.data();
  } else if (s_.two_stage) {
    // Stage 1: the steer point and perturbed copies, projected at once; first converged valid wins.
    // The lane that converges first is the perturbation that happened to land nearest the manifold,
    // not the point toward the sample; candidate_iterations more iterations let the unperturbed
    // point (lane 0, tried first) converge too (plane sample: about 3x fewer iterations with 1).
    // Perturbations: approximately Gaussian (Rng::approx_normal, one draw per coordinate).
    float* c = steer.data() + n;
    const float sigma = static_cast<float>(s_.perturbation) * step;
    bool tangent = false;
    if (s_.tangent_steps) {
      // The step along the manifold's tangent space at the node: the chord toward the target
      // leaves the manifold, and projecting it back can undo most of the step.
      for (int j = 0; j < n; ++j) c[j] = target[j] - nq[j];
      if (space_->tangent_project(nq, c, 1)) {
        float len = 0;
        for (int j = 0; j < n; ++j) len += c[j] * c[j];
        len = std::sqrt(len);
        if (len > 1e-3f * d) {
          tangent = true;
          for (int j = 0; j < n; ++j) steer[j] = nq[j] + c[j] * (step / len);
        }
      }
    }
    std::copy_n(steer.data(), n, c);
    for (int l = 1; l < W; ++l)
      for (int j = 0; j < n; ++j) c[static_cast<std::size_t>(l) * n + j] = rng_.approx_normal() * sigma;
    if (tangent && s_.tangent_perturbation) space_->tangent_project(nq, c + n, W - 1);
    for (int l = 1; l < W; ++l)
      for (int j = 0; j < n; ++j) c[static_cast<std::size_t>(l) * n + j] += steer[j];
    const long it0 = st_.projection_iterations;
    const std::uint32_t conv = project_points(c, W, true, s_.candidate_iterations);
    st_.stage1_iterations += st_.projection_iterations - it0;
    const std::uint32_t good = conv ? conv & check_valid_projected(W) : 0u;
    // The first valid candidates within twice the step, in lane order; if an edge fails, the next
    // candidate is tried (at most edge_attempts).
    int tried = 0;
    if (!conv)
      ++st_.stage1_none_converged;
    else if (!good)
      ++st_.stage1_none_valid;
    std::uint32_t eligible = 0;
    if (good) {
      alignas(64) float dx[W];
      batch_distances(nq, dx);  // the batch holds the candidates (dist(nq, c_l))
      for (int l = 0; l < W; ++l)
        if (((good >> l) & 1u) && dx[l] <= 2 * step && dx[l] > 0.05f * step) eligible |= 1u << l;
    }
    bool probed = !s_.edge_probes || s_.partial_extend;
    for (int l = 0; l < W && !ok && tried < s_.edge_attempts; ++l) {
      if (!((eligible >> l) & 1u)) continue;
      if (tried == 1 && !probed) {
        // The first edge failed: the other candidates' edges are probed together, a few points
        // of each in one batch, and only those whose probes all hold are built.
        probed = true;
        const std::uint32_t before = (1u << l) - 1u;
        eligible = (eligible & before) | probe_edges(nq, c, eligible & ~before, s_.edge_attempts - 1);
        if (!((eligible >> l) & 1u)) continue;
      }
      ++tried;
      std::copy_n(c + static_cast<std::size_t>(l) * n, n, steer.data());
      p = steer.data();
      ok = make_edge(nq, p, false, dense_, s_.partial_extend);
    }
    if (good && !tried) ++st_.stage1_none_in_range;
  } else {
    ok = make_edge(nq, steer.data(), true, dense_);
    if (ok) {
      std::copy_n(dense_.data() + dense_.size() - n, n, steer.data());
      p = steer.data();
      const float dx = dist(nq, p);
      ok = dx <= 2 * step && dx > 0.05f * step;
    }
  }
  if (!ok) {
    ++st_.extends_trapped;
    if (s_.dynamic_domain) {
      float& r = t.radius[near];
      r = std::isfinite(r) ? r * static_cast<float>(1 - s_.domain_alpha) : static_cast<float>(s_.domain_radius);
    }
    return Extend::Trapped;
  }
  if (s_.dynamic_domain && std::isfinite(t.radius[near])) t.radius[near] *= static_cast<float>(1 + s_.domain_alpha);
  // The node is p, or the end of a truncated edge (add() copies it before it touches its tree).
  added = t.add(dense_.data() + dense_.size() - n, near, dense_, std::numeric_limits<float>::infinity());
  return reach && !truncated_ ? Extend::Reached : Extend::Advanced;
}

template <class V>
std::vector<float> Planner<V>::simplify(std::vector<float> path) {
  const int n = dof_;
  std::vector<float> dense, out;
  for (int attempt = 0; attempt < s_.simplify_attempts; ++attempt) {
    const int m = static_cast<int>(path.size()) / n;
    if (m < 3) break;
    const int i = static_cast<int>(rng_.below(static_cast<std::uint64_t>(m - 2)));
    const int j = i + 2 + static_cast<int>(rng_.below(static_cast<std::uint64_t>(m - i - 2)));
    const float* pi = path.data() + static_cast<std::size_t>(i) * n;
    const float* pj = path.data() + static_cast<std::size_t>(j) * n;
    double seg = 0;
    for (int k = i; k < j; ++k)
      seg += dist(path.data() + static_cast<std::size_t>(k) * n, path.data() + static_cast<std::size_t>(k + 1) * n);
    const double keep_below = seg * (1 - 1e-4);  // a shortcut must be this much shorter
    if (dist(pi, pj) >= keep_below) continue;
    if (!make_edge(pi, pj, false, dense, false, keep_below)) continue;
    double len = dist(pi, dense.data());
    const int dm = static_cast<int>(dense.size()) / n;
    for (int k = 1; k < dm; ++k)
      len += dist(dense.data() + static_cast<std::size_t>(k - 1) * n, dense.data() + static_cast<std::size_t>(k) * n);
    if (len >= keep_below) continue;
    out.assign(path.begin(), path.begin() + static_cast<std::ptrdiff_t>(i + 1) * n);
    out.insert(out.end(), dense.begin(), dense.end() - n);  // dense ends with pj, kept from path
    out.insert(out.end(), path.begin() + static_cast<std::ptrdiff_t>(j) * n, path.end());
    path.swap(out);
  }
  return path;
}

template <class V>
PlanResult Planner<V>::plan(const std::vector<double>& start, const std::vector<double>& goal) {
  using clock = std::chrono::steady_clock;
  const std::int64_t cpu0 = s_.measure_cpu_time ? thread_cpu_ns() : 0;
  const auto t0 = clock::now();
  PlanResult r;
  const int n = dof_;
  if (static_cast<int>(start.size()) != n)
    throw Error("start has " + std::to_string(start.size()) + " values, expected " + std::to_string(n));
  if (static_cast<int>(goal.size()) != n) throw Error("goal has " + std::to_string(goal.size()) + " values, expected " + std::to_string(n));
  rng_.reseed(s_.seed);
  st_ = PlannerStats{};
  auto elapsed = [&] { return std::chrono::duration_cast<std::chrono::nanoseconds>(clock::now() - t0).count(); };
  // The end of the timed interval: the wall clock first, so that the CPU clock read is not in it.
  auto stop_clocks = [&] {
    r.planning_time_ns = elapsed();
    if (s_.measure_cpu_time) r.planning_cpu_ns = thread_cpu_ns() - cpu0;
  };
  std::vector<float> fs(start.begin(), start.end()), fg(goal.begin(), goal.end()), x(n), target(n);
  // Endpoints: constraints in double precision; validity by one batched float check of both,
  // with the double-precision reference (and its message) only where that check fails.
  {
    std::vector<float> both(fs);
    both.insert(both.end(), fg.begin(), fg.end());
    // The constraints likewise: a float test first (Space::certainly_on_manifold), the double
    // check only where it is unsure (it was ~14% of plan() on one-iteration plane problems).
    std::uint32_t fast = 0, held = 0;
    for (int k = 0; k < 2; k += W) {  // one batch, or one per endpoint at one lane
      const int m = std::min(W, 2 - k);
      fast |= check_valid(both.data() + static_cast<std::size_t>(k) * n, m) << k;
      held |= (simd::bits<V>(space_->certainly_on_manifold(batch_.data())) & ((1u << m) - 1u)) << k;
    }
    auto verdict = [&](const std::vector<double>& q, bool valid_in_float, bool held_in_float) {
      if (!valid_in_float)
        if (auto v = space_->invalidity(q.data()); !v.empty()) return v;
      if (held_in_float) return std::string();
      ++st_.endpoint_double_checks;
      return space_->constraint_violation(q.data());
    };
    if (auto v = verdict(start, fast & 1u, held & 1u); !v.empty()) {
      r.status = Status::StartInvalid;
      r.reason = "start: " + v;
      return r;
    }
    if (auto v = verdict(goal, fast & 2u, held & 2u); !v.empty()) {
      r.status = Status::GoalInvalid;
      r.reason = "goal: " + v;
      return r;
    }
  }
  const float inf = std::numeric_limits<float>::infinity();
  int a = 0, na = -1, nb = -1;
  bool solved = false;
  // Saturated: a limit of centuries (any value past int64 nanoseconds) means no limit.
  const auto limit_ns = s_.time_limit < 9e9 ? static_cast<std::int64_t>(s_.time_limit * 1e9) : std::numeric_limits<std::int64_t>::max();
  r.status = Status::IterationLimit;
  // An endpoint at a joint limit can round past it in float: the tree roots are clamped (the path
  // still begins and ends at the exact double endpoints).
  for (int j = 0; j < n; ++j) fs[j] = std::clamp(fs[j], lo_[j], hi_[j]), fg[j] = std::clamp(fg[j], lo_[j], hi_[j]);
  trees_[0].clear(n);
  trees_[1].clear(n);
  trees_[0].add(fs.data(), -1, {}, inf);
  trees_[1].add(fg.data(), -1, {}, inf);
  samples_used_ = W;
  const bool projected = s_.projected_samples && space_->constrained();
  // Connect: extend t toward target (a node of the other tree) while every step gets closer to it
  // (a projected step may land anywhere within twice the range, so progress is not guaranteed).
  auto connect = [&](Tree& t, const float* goal_node, int& got) {
    float last = std::numeric_limits<float>::infinity();
    ++st_.connects;
    while (elapsed() <= limit_ns) {
      ++st_.connect_steps;
      const Extend e = extend(t, goal_node, true, got);
      if (e == Extend::Reached) return true;
      if (e == Extend::Trapped) return ++st_.connect_trapped, false;
      const float gap = dist(t.node(got), goal_node);
      if (!(gap < last)) return ++st_.connect_no_progress, false;
      last = gap;
    }
    return false;
  };
  // The direct edge first: on easy problems (few obstacles) the projected start-goal edge is often
  // valid, and it costs about as much as the one or two extensions it replaces per range of
  // distance; when it fails (usually in its first batch of points) the search starts as before
  // (make_edge draws no random numbers, so the rest of the plan is the same).
  if (s_.direct_edge) {
    ++st_.direct_edges;
    if (make_edge(fs.data(), fg.data(), false, dense_)) {
      na = trees_[0].add(dense_.data() + dense_.size() - n, 0, dense_, inf);
      nb = 0;
      solved = true;
    }
  }
  for (r.iterations = 0; r.iterations < s_.max_iterations && !solved; ++r.iterations) {
    if (elapsed() > limit_ns) {
      r.status = Status::TimeLimit;
      break;
    }
    Tree& ta = trees_[a];
    Tree& tb = trees_[1 - a];
    bool on_manifold = false;
    if (projected) {
      // The next sample of the projected batch: an on-manifold target if it converged and is
      // valid, else (as the projection left it) a plain target.
      if (samples_used_ >= W) draw_sample_batch();
      const int l = samples_used_++;
      std::copy_n(samples_.data() + static_cast<std::size_t>(l) * n, n, x.data());
      on_manifold = (samples_ok_ >> l) & 1u;
    } else {
      for (int tries = 0; tries < 100; ++tries) {
        draw_uniform(x.data());
        if (!s_.dynamic_domain) break;
        float d2 = 0;
        const int near = ta.nearest(x.data(), &d2);
        if (std::sqrt(d2) <= ta.radius[near]) break;
      }
    }
    int added = -1;
    const Extend e = extend(ta, x.data(), on_manifold, added);
    // sample_steps > 1: the tree goes on toward the sample, as connect does toward a node, while a
    // step adds a node closer to it than the last; connect then starts from the last such node.
    if (e == Extend::Advanced && s_.sample_steps > 1) {
      float last = dist(ta.node(added), x.data());
      for (int k = 1; k < s_.sample_steps; ++k) {
        ++st_.sample_extra_steps;
        int got = -1;
        const Extend e2 = extend(ta, x.data(), on_manifold, got);
        if (e2 == Extend::Trapped) break;
        const float gap = dist(ta.node(got), x.data());
        if (!(gap < last)) break;
        last = gap;
        added = got;
        if (e2 == Extend::Reached) break;
      }
    }
    if (e != Extend::Trapped) {
      std::copy_n(ta.node(added), n, target.data());
      if (int got = -1; connect(tb, target.data(), got)) {
        solved = true;
        na = added;
        nb = got;
      }
    }
    if (solved) break;
    a = s_.balance ? (trees_[0].size() <= trees_[1].size() ? 0 : 1) : 1 - a;
  }
  r.nodes = static_cast<std::size_t>(trees_[0].size() + trees_[1].size());
  r.stats = st_;
  if (!solved) {
    stop_clocks();
    r.reason = std::string(to_string(r.status)) + " reached after " + std::to_string(r.iterations) + " iterations and " +
               std::to_string(r.nodes) + " nodes";
    return r;
  }
  if (r.iterations < s_.max_iterations) ++r.iterations;
  // Path: root of tree a .. na, then nb .. root of tree b (nb is a copy of na).
  std::vector<float> path;
  {
    const Tree& ta = trees_[a];
    std::vector<int> chain;
    for (int c = na; c >= 0; c = ta.parent[c]) chain.push_back(c);
    std::reverse(chain.begin(), chain.end());
    path.insert(path.end(), ta.node(chain[0]), ta.node(chain[0]) + n);
    for (std::size_t k = 1; k < chain.size(); ++k)
      path.insert(path.end(), ta.edge.begin() + static_cast<std::ptrdiff_t>(ta.edge_begin[chain[k]]),
                  ta.edge.begin() + static_cast<std::ptrdiff_t>(ta.edge_end[chain[k]]));
    const Tree& tb = trees_[1 - a];
    for (int c = nb; tb.parent[c] >= 0; c = tb.parent[c]) {
      const std::size_t b0 = tb.edge_begin[c], e0 = tb.edge_end[c];
      for (std::size_t k = e0 - n; k > b0; k -= n)
        path.insert(path.end(), tb.edge.begin() + static_cast<std::ptrdiff_t>(k - n), tb.edge.begin() + static_cast<std::ptrdiff_t>(k));
      const float* pq = tb.node(tb.parent[c]);
      path.insert(path.end(), pq, pq + n);
    }
    if (a == 1) {
      const int m = static_cast<int>(path.size()) / n;
      for (int i = 0; i < m / 2; ++i)
        std::swap_ranges(path.begin() + static_cast<std::ptrdiff_t>(i) * n, path.begin() + static_cast<std::ptrdiff_t>(i + 1) * n,
                         path.begin() + static_cast<std::ptrdiff_t>(m - 1 - i) * n);
    }
  }
  // Exact endpoints (the float copies differ from the double inputs by rounding only).
  stop_clocks();
  auto to_double = [&](const std::vector<float>& p) {
    std::vector<std::vector<double>> out(p.size() / n);
    for (std::size_t i = 0; i < out.size(); ++i)
      out[i].assign(p.begin() + static_cast<std::ptrdiff_t>(i) * n, p.begin() + static_cast<std::ptrdiff_t>(i + 1) * n);
    if (!out.empty()) {
      out.front() = start;
      out.back() = goal;
    }
    return out;
  };
  r.path = to_double(path);
  r.cost = path_cost(r.path);
  const auto t1 = clock::now();
  r.simplified = s_.simplify ? to_double(simplify(path)) : r.path;
  r.simplified_cost = s_.simplify ? path_cost(r.simplified) : r.cost;
  r.simplify_time_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(clock::now() - t1).count();
  r.status = Status::Solved;
  return r;
}

template class Planner<float>;
#if defined(__AVX2__)
template class Planner<simd::Lanes<8>>;
#endif
#if defined(__AVX512F__)
template class Planner<simd::Lanes<16>>;
#endif

}  // namespace vcmp::planning
