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

namespace vcmp::baseline {
namespace ob = ompl::base;
namespace og = ompl::geometric;

namespace {

// The stacked hinged residual of every constraint and its Jacobian, in double precision.
class StackConstraint : public ob::Constraint {
 public:
  StackConstraint(const ConstraintSet& set, const OmplSettings& s)
      : ob::Constraint(set.dof(), set.rows(), s.tolerance),
        set_(set),
        settings_(s),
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
    if (!settings_.our_projection) return ob::Constraint::project(x);
    std::vector<float> q(x.size());
    for (int j = 0; j < x.size(); ++j) q[j] = static_cast<float>(x[j]);
    const bool ok = vcmp::project<float>(set_, settings_.projection, q.data(), scratch_);
    for (int j = 0; j < x.size(); ++j) x[j] = q[j];
    return ok;
  }

 private:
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
  mutable EvalScratch<double> eval_;
  mutable std::vector<double> e_, J_, q_;
  mutable ProjectionScratch<float> scratch_;
};

class Validity : public ob::StateValidityChecker {
 public:
  Validity(const ob::SpaceInformationPtr& si, const CollisionModel& cm, bool constrained)
      : ob::StateValidityChecker(si), cm_(cm), scratch_(cm), constrained_(constrained), q_(cm.model().dof_count()) {}
  bool isValid(const ob::State* s) const override {
    const double* x = constrained_
                          ? s->as<ob::ConstrainedStateSpace::StateType>()->getState()->as<ob::RealVectorStateSpace::StateType>()->values
                          : s->as<ob::RealVectorStateSpace::StateType>()->values;
    for (std::size_t j = 0; j < q_.size(); ++j) q_[j] = static_cast<float>(x[j]);
    return cm_.valid<float>(q_.data(), scratch_);
  }

 private:
  const CollisionModel& cm_;
  mutable CollisionScratch<float> scratch_;
  bool constrained_;
  mutable std::vector<float> q_;
};

std::vector<double> values(const ob::State* s, int n, bool constrained) {
  const double* x = constrained
                        ? s->as<ob::ConstrainedStateSpace::StateType>()->getState()->as<ob::RealVectorStateSpace::StateType>()->values
                        : s->as<ob::RealVectorStateSpace::StateType>()->values;
  return {x, x + n};
}

}  // namespace

void seed_ompl(std::uint64_t seed) { ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed)); }

planning::PlanResult plan_ompl(const CollisionModel& collision, const ConstraintSet& constraints, const std::vector<double>& start,
                               const std::vector<double>& goal, const OmplSettings& settings) {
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
  ob::SpaceInformationPtr si;
  std::shared_ptr<ob::ProjectedStateSpace> css;
  if (constrained) {
    auto c = std::make_shared<StackConstraint>(constraints, settings);
    css = std::make_shared<ob::ProjectedStateSpace>(ambient, c);
    css->setDelta(settings.delta);
    si = std::make_shared<ob::ConstrainedSpaceInformation>(css);
  } else {
    si = std::make_shared<ob::SpaceInformation>(ambient);
    si->setStateValidityCheckingResolution(settings.resolution / std::max(ambient->getMaximumExtent(), 1e-9));
  }
  si->setStateValidityChecker(std::make_shared<Validity>(si, collision, constrained));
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

  const auto t0 = std::chrono::steady_clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(settings.timeout);
  const ob::PlannerTerminationCondition ptc([deadline] { return std::chrono::steady_clock::now() > deadline; });
  const ob::PlannerStatus status = planner->solve(ptc);
  const auto t1 = std::chrono::steady_clock::now();

  planning::PlanResult r;
  r.planning_time_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
  ob::PlannerData data(si);
  planner->getPlannerData(data);
  r.nodes = data.numVertices();
  if (status != ob::PlannerStatus::EXACT_SOLUTION) {
    r.status = planning::Status::TimeLimit;
    r.reason = "OMPL: " + status.asString();
    return r;
  }
  r.status = planning::Status::Solved;
  // OMPL's path made dense by its own interpolation (manifold traversal when constrained).
  auto path = *pdef->getSolutionPath()->as<og::PathGeometric>();
  path.interpolate();
  for (std::size_t i = 0; i < path.getStateCount(); ++i) r.path.push_back(values(path.getState(i), n, constrained));
  r.simplified = r.path;
  r.cost = r.simplified_cost = planning::path_cost(r.path);
  return r;
}

}  // namespace vcmp::baseline
