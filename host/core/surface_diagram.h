// The broken surface diagram of a surface in R^4 under a view, and the invariants of the
// knotted surface read from it (Carter and Saito's broken surface diagrams).
//
// The shadow in R^3 passes through itself along double curves. Along each, one sheet is
// nearer the 4D eye (larger w, so4.h) and the other farther; the farther sheet is drawn
// broken there. The sheets of the diagram are the connected regions of the surface cut
// along the farther preimages of the double curves. Three sheets meet at each piece of a
// double curve: the near one (over) and the two sides of the broken one (under), and the
// knot group has one generator per sheet and one Wirtinger relation per such piece,
//   x_front = x_over x_back x_over^-1,
// front being the under side the over sheet's normal points to. From it: the Fox
// n-colourings (a colour in Z_n per sheet, 2 over = back + front at every double curve)
// and the Alexander polynomial (Fox calculus, the gcd of the (k-1)-minors of the Alexander
// matrix). These are invariants of the surface: the same in every generic view and at
// every mesh resolution. Near a branch point the broken sheet's two sides are one sheet,
// and the relation makes the over and under colours equal.
//
// A view is generic when the shadow is a generic map's: no region covered twice (two
// sheets on one plane), no fold (the projection direction tangent to the surface along a
// curve), only double curves, triple points and branch points. The invariants are given
// only for generic views; otherwise `problem` says why.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fox_colourings.h"
#include "geometry.h"
#include "knots/knot_diagram.h"
#include "so4.h"
#include "surface_intersections.h"

namespace sb::core {

struct SurfaceDiagram {
  // The double curves.
  size_t closed_curves = 0;
  size_t arcs = 0;            // curves with two ends
  size_t branch_points = 0;   // arc ends inside the surface
  size_t boundary_ends = 0;   // arc ends on the surface's boundary
  size_t triple_points = 0;
  // Genericity.
  bool generic = false;
  size_t coincident_pairs = 0;  // ShadowDoubleCurves::coincident_pairs
  size_t fold_edges = 0;        // mesh edges along which the shadow folds back
  size_t longest_fold = 0;      // fold edges in the longest connected run
  double fold_extent = 0;       // the size of the largest fold curve, a fraction of the shadow's diagonal
  std::string problem;          // empty, or why there are no invariants in this view
  // The broken surface diagram (when generic and consistent).
  size_t sheets = 0;
  size_t relations = 0;  // distinct Wirtinger relations
  std::vector<uint32_t> sheet_of_triangle;  // per triangle: the sheet at its centroid
  std::vector<FoxColourings> colourings;    // n = 3, 5, 7
  // The Alexander polynomial in t, up to units: lowest power 0, leading coefficient > 0.
  // Absent for non-orientable surfaces (and with a problem).
  std::optional<knots::Polynomial> alexander;
  bool has_invariants() const { return generic && problem.empty() && !colourings.empty(); }
  // "curves: 2 closed, 0 arcs, 0 triple points, 0 branch points" and the like.
  std::string curves_summary() const;
  // "3-colourings 9 (3^2), 5-colourings 5, 7-colourings 7; Alexander t^2 - t + 1; 4 sheets".
  std::string invariants_summary() const;
};

struct SurfaceDiagramOptions {
  unsigned threads = 1;  // for the shadow's double curves
  const std::atomic<bool>* cancel = nullptr;  // raised: the result is incomplete, drop it
};

// The diagram of s under view from its double curves (shadow_double_curves(s, view)).
SurfaceDiagram surface_diagram(const Surface& s, const View4& view, const ShadowDoubleCurves& curves);
SurfaceDiagram surface_diagram(const Surface& s, const View4& view, const SurfaceDiagramOptions& options = {});

// Per triangle, the colour of its sheet in d's first non-trivial colouring (the smallest n
// that has one); empty when there is none (only the constant colourings, or no invariants).
// *n_used: that n.
std::vector<glm::vec3> colouring_triangle_colours(const SurfaceDiagram& d, int* n_used = nullptr);

}  // namespace sb::core
