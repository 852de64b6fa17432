#include "ompl_planner.hpp"

#include <ompl/base/ConstrainedSpaceInformation.h>
#include <ompl/base/Constraint.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/base/spaces/constraint/ProjectedStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <chrono>
#include <ctime>

namespace vcmp::baseline {
namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

// The stacked hinged residual of every constraint and its Jacobian, in double precision.
class StackConstraint : public ob::Constraint {
 public:
  StackConstraint(const ConstraintSet& set, const OmplSettings& s, OmplStats& stats)
      : ob::Constraint(set.dof(), set.rows(), s.tolerance),
        set_(set),
        settings_(s),
        stats_(stats),
        eval_(set),
        e_(set.max_rows()),
        J_(set.max_rows() * set.dof()),
        scratch_(set) {
    setMaxIterations(s.max_iterations);
  }

  void function(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out) const override {
    evaluate_all(x, &out, nullptr);
  }
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::MatrixXd> out) const override {
    evaluate_all(x, nullptr, &out);
  }
  bool project(Eigen::Ref<Eigen::VectorXd> x) const override {
    ++stats_.projections;
    const bool ok = settings_.our_projection ? our_project(x) : ob::Constraint::project(x);
    stats_.projection_failures += !ok;
    return ok;
  }

 private:
  bool our_project(Eigen::Ref<Eigen::VectorXd> x) const {
    std::vector<float> q(x.size());
    for (int j = 0; j < x.size(); ++j) q[j] = static_cast<float>(x[j]);
    const bool ok = vcmp::project<float>(set_, settings_.projection, q.data(), scratch_);
    for (int j = 0; j < x.size(); ++j) x[j] = q[j];
    return ok;
  }

  void evaluate_all(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd>* f, Eigen::Ref<Eigen::MatrixXd>* jac) const {
    const int nd = set_.dof();
    q_.assign(x.data(), x.data() + nd);
    if (set_.model()) forward_kinematics(*set_.model(), q_.data(), *eval_.kin);
    int row = 0;
    for (const auto& c : set_.constraints()) {
      std::fill(J_.begin(), J_.begin() + c.rows * nd, 0.0);
      evaluate(set_, c, q_.data(), eval_, e_.data(), J_.data());
      for (int r = 0; r < c.rows; ++r) {
        if (f) (*f)[row + r] = e_[r];
        if (jac)
          for (int j = 0; j < nd; ++j) (*jac)(row + r, j) = J_[r * nd + j];
      }
      row += c.rows;
    }
  }

  const ConstraintSet& set_;
  OmplSettings settings_;
  OmplStats& stats_;
  mutable EvalScratch<double> eval_;
  mutable std::vector<double> e_, J_, q_;
  mutable ProjectionScratch<float> scratch_;
};

const double* ambient_values(const ob::State* s, bool constrained) {
  return constrained ? s->as<ob::ConstrainedStateSpace::StateType>()->getState()->as<ob::RealVectorStateSpace::StateType>()->values
                     : s->as<ob::RealVectorStateSpace::StateType>()->values;
}

// Collision-free (our checker, one float lane) and, when constrained, inside the joint limits (OMPL's
// projection and geodesic steps do not respect the bounds).
class Validity : public ob::StateValidityChecker {
 public:
  Validity(const ob::SpaceInformationPtr& si, const CollisionModel& cm, bool constrained, OmplStats& stats)
      : ob::StateValidityChecker(si), cm_(cm), scratch_(cm), constrained_(constrained), stats_(stats), q_(cm.model().dof_count()) {}
  bool isValid(const ob::State* s) const override {
    ++stats_.validity_checks;
    const bool inside = !constrained_ || si_->satisfiesBounds(s);
    const bool ok = inside && collision_free(ambient_values(s, constrained_));
    stats_.out_of_bounds += !inside;
    stats_.invalid_states += !ok;
    return ok;
  }

 private:
  bool collision_free(const double* x) const {
    for (std::size_t j = 0; j < q_.size(); ++j) q_[j] = static_cast<float>(x[j]);
    return cm_.valid<float>(q_.data(), scratch_);
  }
  const CollisionModel& cm_;
  mutable CollisionScratch<float> scratch_;
  bool constrained_;
  OmplStats& stats_;
  mutable std::vector<float> q_;
};

// Samples on the manifold inside the bounds (OmplSettings::bounded_sampling): an ambient draw,
// projected, redrawn while the projection fails or leaves the bounds.
class BoundedProjectedSampler : public ob::StateSampler {
 public:
  BoundedProjectedSampler(const ob::ProjectedStateSpace* space, int attempts, OmplStats& stats)
      : ob::StateSampler(space), css_(space), ambient_(space->getSpace()->allocStateSampler()), attempts_(attempts), stats_(stats) {}
  void sampleUniform(ob::State* s) override {
    draw(s, [&](ob::State* a) { ambient_->sampleUniform(a); });
  }
  void sampleUniformNear(ob::State* s, const ob::State* near, double distance) override {
    const ob::State* n = near->as<ob::ConstrainedStateSpace::StateType>()->getState();
    draw(s, [&](ob::State* a) { ambient_->sampleUniformNear(a, n, distance); });
  }
  void sampleGaussian(ob::State* s, const ob::State* mean, double stddev) override {
    const ob::State* m = mean->as<ob::ConstrainedStateSpace::StateType>()->getState();
    draw(s, [&](ob::State* a) { ambient_->sampleGaussian(a, m, stddev); });
  }

 private:
  template <class Draw>
  void draw(ob::State* s, Draw&& ambient_draw) {
    ++stats_.samples;
    ob::State* a = s->as<ob::ConstrainedStateSpace::StateType>()->getState();
    for (int k = 0; k < attempts_; ++k) {
      ++stats_.sample_draws;
      ambient_draw(a);
      if (css_->getConstraint()->project(s) && css_->satisfiesBounds(s)) return;
    }
    css_->enforceBounds(s);  // as OMPL's sampler: the last draw, clamped
  }
  const ob::ProjectedStateSpace* css_;
  ob::StateSamplerPtr ambient_;
  int attempts_;
  OmplStats& stats_;
};

// Stock ProjectedStateSpace with counted geodesics and, optionally, the bounded sampler.
class CountingProjectedSpace : public ob::ProjectedStateSpace {
 public:
  CountingProjectedSpace(const ob::StateSpacePtr& ambient, const ob::ConstraintPtr& c, const OmplSettings& s, OmplStats& stats)
      : ob::ProjectedStateSpace(ambient, c),
        bounded_(s.bounded_sampling),
        truncated_(s.truncated_interpolation),
        attempts_(std::max(1, s.sample_attempts)),
        stats_(stats) {}
  void interpolate(const ob::State* from, const ob::State* to, double t, ob::State* state) const override {
    if (!truncated_ || t >= 1) return ob::ProjectedStateSpace::interpolate(from, to, t, state);
    walk(from, to, t * distance(from, to), state);
  }
  bool discreteGeodesic(const ob::State* from, const ob::State* to, bool interpolate, std::vector<ob::State*>* geodesic) const override {
    ++stats_.geodesics;
    const bool ok = ob::ProjectedStateSpace::discreteGeodesic(from, to, interpolate, geodesic);
    stats_.geodesic_failures += !ok;
    return ok;
  }
  ob::StateSamplerPtr allocDefaultStateSampler() const override {
    if (bounded_) return std::make_shared<BoundedProjectedSampler>(this, attempts_, stats_);
    return ob::ProjectedStateSpace::allocDefaultStateSampler();
  }
  ob::StateSamplerPtr allocStateSampler() const override {
    if (bounded_) return std::make_shared<BoundedProjectedSampler>(this, attempts_, stats_);
    return ob::ProjectedStateSpace::allocStateSampler();
  }

 private:
  // From `from` toward `to` along the manifold for at most `length` (delta steps, each projected;
  // stops where a step fails to project, deviates above lambda x delta or makes no progress).
  void walk(const ob::State* from, const ob::State* to, double length, ob::State* out) const {
    ++stats_.geodesics;
    copyState(out, from);
    ob::State* next = allocState();
    double dist = distance(from, to), travelled = 0;
    while (travelled < length && dist > delta_) {
      ob::WrapperStateSpace::interpolate(out, to, delta_ / dist, next);
      double step = 0;
      if (!constraint_->project(next) || (step = distance(out, next)) > lambda_ * delta_) break;
      const double d = distance(next, to);
      if (d >= dist) break;
      copyState(out, next);
      dist = d;
      travelled += step;
    }
    freeState(next);
  }

  bool bounded_, truncated_;
  int attempts_;
  OmplStats& stats_;
};

std::vector<double> values(const ob::State* s, int n, bool constrained) {
  const double* x = ambient_values(s, constrained);
  return {x, x + n};
}

}  // namespace

std::shared_ptr<ob::Constraint> make_constraint(const ConstraintSet& constraints, const OmplSettings& settings, OmplStats& stats) {
  return std::make_shared<StackConstraint>(constraints, settings, stats);
}

void seed_ompl(std::uint64_t seed) { ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed)); }

planning::PlanResult plan_ompl(const CollisionModel& collision, const ConstraintSet& constraints, const std::vector<double>& start,
                               const std::vector<double>& goal, const OmplSettings& settings, OmplStats* stats_out) {
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  const Model& m = collision.model();
  const int n = m.dof_count();
  if (static_cast<int>(start.size()) != n || static_cast<int>(goal.size()) != n) throw Error("OMPL baseline: start/goal size mismatch");
  auto ambient = std::make_shared<ob::RealVectorStateSpace>(n);
  ob::RealVectorBounds bounds(n);
  for (int j = 0; j < n; ++j) {
    bounds.setLow(j, m.dofs[j].lower);
    bounds.setHigh(j, m.dofs[j].upper);
  }
  ambient->setBounds(bounds);

  const bool constrained = !constraints.empty();
  OmplStats stats;
  ob::SpaceInformationPtr si;
  std::shared_ptr<ob::ProjectedStateSpace> css;
  if (constrained) {
    auto c = make_constraint(constraints, settings, stats);
    css = std::make_shared<CountingProjectedSpace>(ambient, c, settings, stats);
    css->setDelta(settings.delta);
    css->setLambda(settings.lambda);
    si = std::make_shared<ob::ConstrainedSpaceInformation>(css);
  } else {
    si = std::make_shared<ob::SpaceInformation>(ambient);
    si->setStateValidityCheckingResolution(settings.resolution / std::max(ambient->getMaximumExtent(), 1e-9));
  }
  si->setStateValidityChecker(std::make_shared<Validity>(si, collision, constrained, stats));
  si->setup();

  ob::ScopedState<> s(si), g(si);
  for (int j = 0; j < n; ++j) {
    s[j] = start[j];
    g[j] = goal[j];
  }
  if (constrained) {  // start and goal on OMPL's manifold, to OMPL's own tolerance
    css->getConstraint()->project(s.get());
    css->getConstraint()->project(g.get());
  }
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(s, g);
  auto planner = std::make_shared<og::RRTConnect>(si);
  if (settings.range > 0) planner->setRange(settings.range);
  planner->setProblemDefinition(pdef);
  planner->setup();

  stats = OmplStats{};  // count solve() only
  timespec c0{}, c1{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(settings.timeout);
  const long budget = settings.max_projections;
  const ob::PlannerTerminationCondition ptc(
      [deadline, budget, &stats] { return (budget > 0 && stats.projections >= budget) || std::chrono::steady_clock::now() > deadline; });
  const ob::PlannerStatus status = planner->solve(ptc);
  const auto t1 = std::chrono::steady_clock::now();
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
  stats.cpu_time_ns = (c1.tv_sec - c0.tv_sec) * 1'000'000'000LL + (c1.tv_nsec - c0.tv_nsec);

  planning::PlanResult r;
  r.planning_time_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
  ob::PlannerData data(si);
  planner->getPlannerData(data);
  r.nodes = data.numVertices();
  r.iterations = stats.samples;
  if (stats_out) *stats_out = stats;
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    r.status = planning::Status::TimeLimit;
    r.reason = "OMPL: " + status.asString();
    return r;
  }
  r.status = planning::Status::Solved;
  auto path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  if (!constrained) {
    path.interpolate();
    for (std::size_t i = 0; i < path.getStateCount(); ++i) r.path.push_back(values(path.getState(i), n, false));
  } else {  // each edge as the manifold walk RRTConnect's motion check validated (delta steps)
    r.path.push_back(values(path.getState(0), n, true));
    std::vector<ob::State*> walk;
    for (std::size_t i = 1; i < path.getStateCount(); ++i) {
      css->discreteGeodesic(path.getState(i - 1), path.getState(i), false, &walk);
      for (std::size_t k = 1; k < walk.size(); ++k) r.path.push_back(values(walk[k], n, true));
      r.path.push_back(values(path.getState(i), n, true));
      for (ob::State* w : walk) css->freeState(w);
      walk.clear();
    }
  }
  r.simplified = r.path;
  r.cost = r.simplified_cost = planning::path_cost(r.path);
  return r;
}

}  // namespace vcmp::baseline
