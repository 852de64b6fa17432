#include "vcmp/projection/project.hpp"

namespace vcmp {

#define VCMP_PROJECT_INSTANTIATE(V)    \
  template class ProjectionScratch<V>; \
  template simd::Mask<V> project<V>(const ConstraintSet&, const ProjectionSettings&, V*, ProjectionScratch<V>&, ProjectMode);
VCMP_PROJECT_INSTANTIATE(double)
VCMP_PROJECT_INSTANTIATE(float)
#if defined(__AVX2__)
VCMP_PROJECT_INSTANTIATE(simd::Lanes<8>)
#endif
#if defined(__AVX512F__)
VCMP_PROJECT_INSTANTIATE(simd::Lanes<16>)
#endif

ProjectionMethod projection_method_from_string(const std::string& s) {
  if (s == "inner_lm") return ProjectionMethod::InnerLM;
  if (s == "outer_lm") return ProjectionMethod::OuterLM;
  if (s == "gradient_descent") return ProjectionMethod::GradientDescent;
  throw Error("projection method '" + s + "' is not one of inner_lm, outer_lm, gradient_descent");
}

std::string to_string(ProjectionMethod m) {
  switch (m) {
    case ProjectionMethod::InnerLM:
      return "inner_lm";
    case ProjectionMethod::OuterLM:
      return "outer_lm";
    case ProjectionMethod::GradientDescent:
      return "gradient_descent";
  }
  return "?";
}

bool project_reference(const ConstraintSet& set, const ProjectionSettings& settings, std::vector<double>& q, int* iterations) {
  if (static_cast<int>(q.size()) != set.dof())
    throw Error("projection: configuration has " + std::to_string(q.size()) + " values, expected " + std::to_string(set.dof()));
  ProjectionScratch<double> s(set);
  const bool ok = project(set, settings, q.data(), s);
  if (iterations) *iterations = s.iterations;
  return ok;
}

}  // namespace vcmp
