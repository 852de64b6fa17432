// Quasi-static check of a whole-body path: at every waypoint and every point interpolated at the
// resolution, the worst foot/task-space pose error, centre-of-mass margin in the support polygon,
// closed-loop length error, hand relative pose error and collision overlap.
#pragma once

#include <string>
#include <vector>

#include "vcmp/io/problem.hpp"

namespace vcmp::whole_body {

struct Worst {
  double value = 0;  // worst error (or, for com_margin, the smallest signed margin)
  std::size_t point = 0;
  std::string constraint;  // name of the constraint (or link) that gives it
  bool present = false;    // the problem has this kind of constraint
};

struct QuasiStaticReport {
  std::size_t points = 0;  // waypoints plus interpolated points checked
  Worst pose;              // task-space / fixed-pose residual (feet on the ground), world reference
  Worst com_margin;        // signed distance of the CoM xy to the polygon boundary (> 0 inside), metres
  Worst loop;              // |distance - rod length| beyond its bounds, metres
  Worst relative;          // relative pose residual (hands holding the box)
  Worst collision;         // deepest overlap, metres (0 when collision-free)
  bool ok(double tolerance) const;
  std::string text(double tolerance) const;
};

/// Checks `path` (interpolated so consecutive points are at most `resolution` apart). Kinematics
/// and the CoM margin / loop lengths are computed here in double precision from the model; pose
/// residuals use the constraint library's double-precision reference (`violations`).
QuasiStaticReport quasi_static_check(const Problem& p, const std::vector<std::vector<double>>& path, double resolution);

/// The worse of two reports, value by value (e.g. a result's raw and simplified paths); points add up.
QuasiStaticReport worst_of(const QuasiStaticReport& a, const QuasiStaticReport& b);

/// A whole-body problem: a floating base, or a CoM, closed-loop or relative-pose constraint
/// (`vcmp validate` runs the quasi-static check on these).
bool is_whole_body(const Problem& p);

}  // namespace vcmp::whole_body
