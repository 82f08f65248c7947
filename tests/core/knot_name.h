// The knot type of a closed polygon, for tests that must show an operation keeps it: the
// host's crossing analysis, Jones and Alexander polynomials and the table lookup, under
// one view (identity by default: the diagram in x, y, larger z over). SB_KNOTS_TABLE
// names the table.
#pragma once

#include <string>
#include <vector>

#include <core/knots/knot_diagram.h>

namespace sb::test {

struct KnotType {
  std::string name;         // "5_2"; empty when there is no diagram or no match
  bool mirror = false;
  core::knots::Polynomial jones;
  std::string gauss;        // the classical Gauss code of the diagram
  std::string error;        // why there is no diagram
};

// pts: dim doubles per point (dim 2 to 4; 2D points get z = 0), one closed curve.
inline KnotType knot_type(const std::vector<double>& pts, uint32_t dim, const core::View4& view = {}) {
  KnotType k;
  core::Curve c;
  c.closed = true;
  c.source_dim = dim < 4 ? 3 : 4;
  for (size_t i = 0; i + dim <= pts.size(); i += dim)
    c.positions.emplace_back(pts[i], dim > 1 ? pts[i + 1] : 0, dim > 2 ? pts[i + 2] : 0, dim > 3 ? pts[i + 3] : 0);
  c.arc_length.assign(c.positions.size(), 0.0);
  for (size_t i = 1; i < c.positions.size(); ++i)
    c.arc_length[i] = c.arc_length[i - 1] + glm::length(c.positions[i] - c.positions[i - 1]);
  auto d = core::knots::analyse({&c}, view, &k.error);
  if (!d) return k;
  k.gauss = d->gauss;
  k.jones = core::knots::jones(*d);
  if (d->crossings.empty()) {
    k.name = "0_1";
    return k;
  }
  const auto alex = core::knots::alexander(*d);
  if (auto name = core::knots::identify(k.jones, alex, SB_KNOTS_TABLE, &k.mirror)) k.name = *name;
  return k;
}

}  // namespace sb::test
