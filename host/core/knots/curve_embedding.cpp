#include "core/knots/curve_embedding.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/proximity.h"

namespace sb::core::knots {

bool curves_meet(const std::vector<const Curve*>& curves, double rel_tol) {
  struct Seg {
    uint32_t curve, index, count;  // count: the curve's segments, for the wrap-around neighbour
    bool closed;
    glm::dvec4 a, b;
    double lo, hi;  // along the sweep axis
  };
  std::vector<Seg> segs;
  glm::dvec4 lo(1e300), hi(-1e300);
  for (uint32_t c = 0; c < curves.size(); ++c) {
    if (!curves[c]) continue;
    std::vector<glm::dvec4> p = curves[c]->positions;
    const bool closed = curves[c]->closed;
    if (closed && p.size() > 1 && p.front() == p.back()) p.pop_back();
    const size_t n = closed ? (p.size() > 2 ? p.size() : 0) : (p.size() > 0 ? p.size() - 1 : 0);
    for (size_t i = 0; i < n; ++i) segs.push_back({c, uint32_t(i), uint32_t(n), closed, p[i], p[(i + 1) % p.size()], 0, 0});
    for (const auto& q : p) lo = glm::min(lo, q), hi = glm::max(hi, q);
  }
  if (segs.empty()) return false;
  const glm::dvec4 extent = hi - lo;
  const double tol = rel_tol * glm::length(extent);
  int axis = 0;  // sweep along the widest axis: the fewest pairs overlap there
  for (int k = 1; k < 4; ++k)
    if (extent[k] > extent[axis]) axis = k;
  for (Seg& s : segs) s.lo = std::min(s.a[axis], s.b[axis]) - tol, s.hi = std::max(s.a[axis], s.b[axis]) + tol;
  std::sort(segs.begin(), segs.end(), [](const Seg& x, const Seg& y) { return x.lo < y.lo; });
  auto neighbours = [](const Seg& x, const Seg& y) {
    if (x.curve != y.curve) return false;
    const uint32_t d = x.index > y.index ? x.index - y.index : y.index - x.index;
    return d <= 1 || (x.closed && d == x.count - 1);
  };
  for (size_t i = 0; i < segs.size(); ++i)
    for (size_t j = i + 1; j < segs.size() && segs[j].lo <= segs[i].hi; ++j) {
      const Seg &x = segs[i], &y = segs[j];
      if (neighbours(x, y)) continue;
      bool apart = false;
      for (int k = 0; k < 4 && !apart; ++k)
        apart = std::max(x.a[k], x.b[k]) + tol < std::min(y.a[k], y.b[k]) ||
                std::max(y.a[k], y.b[k]) + tol < std::min(x.a[k], x.b[k]);
      if (apart) continue;
      if (closest_points_segment_segment(&x.a[0], &x.b[0], &y.a[0], &y.b[0], 4).distance <= tol) return true;
    }
  return false;
}

}  // namespace sb::core::knots
