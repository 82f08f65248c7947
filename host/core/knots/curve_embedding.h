// Whether curves in R^4 meet themselves or each other: the view-independent fact behind
// "embedded" for curve items. A shadow that crosses itself in one view (a curve in R^4,
// or a 3D curve that a 4D view flattens) says nothing about the curve itself.
#pragma once

#include <vector>

#include "core/geometry.h"

namespace sb::core::knots {

// True when two segments that share no vertex (of one curve or of two) come within
// rel_tol of the curves' 4D bounding-box diagonal. A closed curve's repeated last point
// is dropped, as analyse does. [any thread]
bool curves_meet(const std::vector<const Curve*>& curves, double rel_tol = 1e-9);

}  // namespace sb::core::knots
