// Python bindings: planning problems (load, plan, check, project).
#include "vcmp/io/problem.hpp"

#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "arrays.hpp"

namespace vcmp::python {
namespace {

using V = simd::Default;
constexpr int W = simd::width<V>;

/// The problem with extra "key=value" settings applied (a copy: the caller's problem is unchanged).
Problem with_settings(const Problem& p, const std::vector<std::string>& sets) {
  Problem c = p;
  for (const auto& kv : sets) apply_setting(c, kv);
  c.settings.check();
  return c;
}

/// Configurations in lane batches (padded with the last row), run through `f(batch, lanes)`.
template <class F>
void for_batches(const std::vector<std::vector<double>>& q, int dof, F&& f) {
  std::vector<V> batch(dof);
  alignas(64) float lane[W];
  for (std::size_t b = 0; b < q.size(); b += W) {
    const int lanes = static_cast<int>(std::min<std::size_t>(W, q.size() - b));
    for (int j = 0; j < dof; ++j) {
      for (int l = 0; l < W; ++l) lane[l] = static_cast<float>(q[b + std::min(l, lanes - 1)][j]);
      batch[j] = simd::load<V>(lane);
    }
    f(b, lanes, batch.data());
  }
}

py::dict stats_dict(const planning::PlannerStats& s) {
  py::dict d;
  planning::for_each_counter(s, [&](const char* name, long v) { d[name] = v; });
  return d;
}

}  // namespace

void bind_problem(py::module_& mod) {
  using planning::PlanResult;
  py::class_<PlanResult>(mod, "PlanResult", "Result of Problem.plan().")
      .def_property_readonly("solved", &PlanResult::solved)
      .def_property_readonly("status", [](const PlanResult& r) { return std::string(planning::to_string(r.status)); })
      .def_readonly("reason", &PlanResult::reason, "why it is unsolved (empty when solved)")
      .def_property_readonly(
          "path", [](const PlanResult& r) { return to_array(r.path, r.path.empty() ? 0 : static_cast<int>(r.path[0].size())); },
          "dense raw path, (n, dof), start to goal (empty when unsolved)")
      .def_property_readonly(
          "simplified",
          [](const PlanResult& r) { return to_array(r.simplified, r.simplified.empty() ? 0 : static_cast<int>(r.simplified[0].size())); },
          "dense simplified path (the raw path when simplify is off)")
      .def_readonly("iterations", &PlanResult::iterations)
      .def_readonly("nodes", &PlanResult::nodes)
      .def_readonly("planning_time_ns", &PlanResult::planning_time_ns)
      .def_readonly("simplify_time_ns", &PlanResult::simplify_time_ns)
      .def_readonly("cost", &PlanResult::cost, "joint-space length of the raw path")
      .def_readonly("simplified_cost", &PlanResult::simplified_cost)
      .def_property_readonly(
          "stats", [](const PlanResult& r) { return stats_dict(r.stats); }, "planner counters")
      .def("__repr__", [](const PlanResult& r) {
        return "<vcmp.PlanResult " + std::string(planning::to_string(r.status)) + ", " + std::to_string(r.iterations) + " iterations, " +
               std::to_string(r.planning_time_ns / 1000) + " us>";
      });

  py::class_<Problem, std::shared_ptr<Problem>>(mod, "Problem",
                                                "A planning problem (robot, scene, constraints, start, goal, settings); "
                                                "see docs/problem.md. Immutable: settings are given per call.")
      .def_readonly("source", &Problem::source)
      .def_property_readonly("robot", [](const Problem& p) { return std::const_pointer_cast<Model>(p.model); })
      .def_property_readonly("dof", [](const Problem& p) { return p.model->dof_count(); })
      .def_property_readonly(
          "start", [](const Problem& p) { return to_array(p.start); }, "start (projected onto the manifold if needed)")
      .def_property_readonly("goal", [](const Problem& p) { return to_array(p.goal); })
      .def_property_readonly("constrained", [](const Problem& p) { return p.constraints != nullptr; })
      .def_property_readonly("obstacles", [](const Problem& p) { return p.environment ? p.environment->size() : 0; })
      .def_property_readonly(
          "settings", [](const Problem& p) { return py::module_::import("json").attr("loads")(settings_json(p)); },
          "planner and projection settings (dict)")
      .def(
          "plan",
          [](const Problem& p, std::optional<long long> seed, std::optional<Array> start, std::optional<Array> goal,
             const std::vector<std::string>& settings) {
            Problem c = with_settings(p, settings);
            if (seed) {
              if (*seed < 0) throw Error("seed must be >= 0");
              c.settings.seed = static_cast<std::uint64_t>(*seed);
            }
            std::vector<double> a = start ? rows(*c.model, *start, "start").at(0) : c.start;
            std::vector<double> b = goal ? rows(*c.model, *goal, "goal").at(0) : c.goal;
            py::gil_scoped_release release;
            planning::Planner<V> planner(c.space<V>(), c.settings);
            return planner.plan(a, b);
          },
          py::arg("seed") = py::none(), py::arg("start") = py::none(), py::arg("goal") = py::none(),
          py::arg("settings") = std::vector<std::string>{},
          "Plans start -> goal (the problem's unless given; both must be valid and on the manifold). `settings`: "
          "'key=value' strings as `vcmp plan --set` takes. The GIL is released while planning.")
      .def(
          "check_path",
          [](const Problem& p, Array path) {
            const auto q = rows(*p.model, path, "path");
            auto space = p.space<float>();
            const auto c = planning::check_path(*space, q, p.settings.resolution, p.constraints != nullptr, &p.start, &p.goal);
            py::dict d;
            d["ok"] = c.ok;
            d["message"] = c.message;
            d["worst_residual"] = c.worst_residual;
            d["largest_gap"] = c.largest_gap;
            return d;
          },
          py::arg("path"),
          "Independent double-precision check (as `vcmp validate`): waypoints and interpolated points against limits, "
          "collisions and constraints, gaps against the resolution, endpoints against start and goal.")
      .def(
          "valid",
          [](const Problem& p, Array q) {
            const auto qs = rows(*p.model, q, "q");
            auto space = p.space<V>();
            py::array_t<bool> out(static_cast<py::ssize_t>(qs.size()));
            bool* o = out.mutable_data();
            for_batches(qs, p.model->dof_count(), [&](std::size_t b, int lanes, const V* x) {
              const std::uint32_t bits = simd::bits<V>(space->valid(x));
              for (int l = 0; l < lanes; ++l) o[b + l] = (bits >> l) & 1u;
            });
            return out;
          },
          py::arg("q"), "Per row of q (float, batched as the planner checks): within joint limits and collision-free.")
      .def(
          "explain",
          [](const Problem& p, Array q) -> std::optional<std::string> {
            const auto qs = rows(*p.model, q, "q");
            if (qs.size() != 1) throw Error("explain takes one configuration");
            if (auto r = p.collision->explain(qs[0])) return r->message;
            return std::nullopt;
          },
          py::arg("q"), "None if q is valid (double precision), else what is violated (joint limit, or what hits what).")
      .def(
          "project",
          [](const Problem& p, Array q) {
            const auto qs = rows(*p.model, q, "q");
            const int n = p.model->dof_count();
            auto space = p.space<V>();
            Array out({static_cast<py::ssize_t>(qs.size()), static_cast<py::ssize_t>(n)});
            py::array_t<bool> ok(static_cast<py::ssize_t>(qs.size()));
            auto o = out.mutable_unchecked<2>();
            bool* k = ok.mutable_data();
            for_batches(qs, n, [&](std::size_t b, int lanes, const V* x) {
              std::vector<V> y(x, x + n);
              const std::uint32_t bits = simd::bits<V>(space->project(y.data(), false));
              for (int l = 0; l < lanes; ++l) {
                for (int j = 0; j < n; ++j) o(static_cast<py::ssize_t>(b + l), j) = simd::lane(y[j], l);
                k[b + l] = (bits >> l) & 1u;
              }
            });
            return py::make_tuple(out, ok);
          },
          py::arg("q"),
          "Projects each row of q onto the constraint manifold (float, batched, the planner's projection): "
          "(projected rows, converged per row). Unconstrained problems return q unchanged.")
      .def(
          "residual",
          [](const Problem& p, Array q) {
            const auto qs = rows(*p.model, q, "q");
            py::array_t<double> out(static_cast<py::ssize_t>(qs.size()));
            double* o = out.mutable_data();
            for (std::size_t i = 0; i < qs.size(); ++i) o[i] = p.constraints ? max_violation(*p.constraints, qs[i]) : 0.0;
            return out;
          },
          py::arg("q"), "Largest constraint residual norm per row (double precision; 0 when unconstrained).");

  mod.def(
      "load_problem",
      [](const std::string& path, const std::vector<std::string>& settings) {
        return std::make_shared<Problem>(load_problem(path, settings));
      },
      py::arg("path"), py::arg("settings") = std::vector<std::string>{},
      "Reads a problem file (docs/problem.md); `settings`: 'key=value' overrides. Raises vcmp.Error naming the file and field.");
  mod.def(
      "load_problem_string",
      [](const std::string& text, const std::string& base_dir, const std::vector<std::string>& settings) {
        return std::make_shared<Problem>(load_problem_string(text, "<string>", base_dir, settings));
      },
      py::arg("text"), py::arg("base_dir") = ".", py::arg("settings") = std::vector<std::string>{},
      "A problem from JSON text; relative paths resolve against base_dir.");
  mod.def("example_directory", &example_directory, "Directory of the shipped example problems.");
  mod.attr("lanes") = W;
}

}  // namespace vcmp::python
