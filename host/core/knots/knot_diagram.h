// Crossing analysis of curves under the current view, and knot invariants from it.
// Used by rendering (knot_diagram mode), sound (crossing events), export and --info.
//
// Conventions (documented in full in docs/KNOTS.md):
//   - The diagram is the projection of the curves' shadow positions onto the screen plane
//     (shadow x right, y up, viewer on +z); "over" is the strand with the larger shadow z.
//   - sign = +1 when cross(over direction, under direction) > 0 in the screen plane (the
//     right-handed crossing of the oriented-link convention; the right trefoil has writhe +3).
//   - gauss, signed_gauss and pd are the text Regina's Link.fromGauss, fromOrientedGauss and
//     fromPD accept (KnotInfo / Knot Atlas / SnapPy conventions for PD).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry.h"
#include "core/so4.h"

namespace sb::core::knots {

struct Crossing {
  uint32_t index;             // 1-based crossing number, in order of first passage along the curves
  uint32_t over_component, under_component;
  uint32_t over_segment, under_segment;  // segment i joins point i and i+1 (mod n if closed)
  double over_t, under_t;     // parameter along that segment in [0, 1)
  double over_s, under_s;     // arc length from the component's point 0, in shadow space [su]
  int sign;                   // +1 right-handed, -1 left-handed (the usual oriented convention)
  glm::dvec2 position;        // screen-plane position (shadow x, y) [su]
  double over_z, under_z;     // shadow z of the two strands [su]
};

// One passage of a component through a crossing, in order along the component.
struct Passage {
  uint32_t crossing;          // Crossing::index (1-based)
  bool over;
};

// A diagram: crossings in order along each component, and the codes derived from them.
struct KnotDiagram {
  std::vector<Crossing> crossings;            // sorted by index (crossings[i].index == i + 1)
  std::vector<std::vector<Passage>> passages; // per component, in order from its point 0
  std::vector<std::array<int, 4>> pd_tuples;  // per crossing (same order): the PD 4-tuple
  uint32_t components = 0;                    // including those with no crossing
  int writhe = 0;
  std::string gauss;          // classical Gauss code, Regina's fromGauss text (knots only, else empty)
  std::string signed_gauss;   // oriented Gauss code, Regina's fromOrientedGauss text (knots only)
  std::string pd;             // PD code, Regina's fromPD text, e.g. "[[1,5,2,4],[3,1,4,6],[5,3,6,2]]"
  bool perturbed = false;     // the view was nudged to avoid a degenerate projection
  std::string note;           // what was degenerate, when perturbed (and other caveats)
  glm::dmat4 rotation_used{1.0};  // the view rotation the crossings were computed in
};

struct Polynomial {           // a Laurent polynomial: coeffs[i] multiplies x^(min_power + i)
  int min_power = 0;
  std::vector<long long> coeffs;  // no leading/trailing zeros; empty = the zero polynomial
  bool operator==(const Polynomial&) const = default;
};

// Analyses closed curves under view. Near-degenerate projections (tangential crossings,
// crossings at a vertex, a view along a segment, triple points, strands meeting in z) are
// detected; the view is then perturbed by a tiny deterministic rotation until the projection
// is generic (perturbed = true, note says why). Returns nullopt with *error when no generic
// view is found (e.g. the curve really intersects itself) or the input is unusable.
std::optional<KnotDiagram> analyse(const std::vector<const Curve*>& curves, const View4& view,
                                   std::string* error);

// Builds a diagram from PD text ("[[1,5,2,4],...]" or "PD[X[1,5,2,4], ...]"), labels as
// Regina/KnotInfo use them (consecutive along each component). Geometry fields are zero.
std::optional<KnotDiagram> diagram_from_pd(const std::string& pd_text, std::string* error);

// Jones polynomial in x = t^(1/2) (Regina's convention), by Kauffman-bracket contraction
// over a frontier of open arcs (no 2^n state enumeration). Links: same normalisation,
// V(unknot) = 1.
Polynomial jones(const KnotDiagram& d);
// Alexander polynomial in t from a first minor of the Alexander matrix, normalised:
// symmetric (min_power = -max_power for knots), positive leading coefficient. This is the
// Conway-normalised Delta up to an overall sign (Delta(1) = -1 for e.g. 4_1). Zero
// polynomial (empty coeffs) for split diagrams.
Polynomial alexander(const KnotDiagram& d);

// Signature of the diagram's knot or link, sign(V + V^T) for a Seifert matrix V (the
// convention in which positive knots have negative signature: the right trefoil, writhe
// +3, has -2), by the Gordon-Litherland formula from a checkerboard surface's Goeritz
// matrix, exactly. Components without crossings add 0. nullopt for a split diagram (its
// faces are not one plane's) or tuples that are not a diagram.
std::optional<int> signature(const KnotDiagram& d);
// The signature (positive minus negative eigenvalues) of a symmetric integer matrix,
// exactly (symmetric elimination over the rationals).
int symmetric_signature(const std::vector<std::vector<long long>>& m);

// Mirror image of a Jones polynomial (x -> 1/x).
Polynomial mirror(const Polynomial& p);
// "x^-4 - x^-2 + 1" style text; var is the variable name.
std::string to_string(const Polynomial& p, const std::string& var = "x");
// {"min_power": k, "coeffs": [...]} as JSON text.
std::string to_json(const Polynomial& p);

// Looks the invariants up in a table (a path to assets/knots/invariants.json, or the JSON
// text itself when it starts with '{'). Returns the name ("5_2") and sets *mirror when the
// Jones polynomial matches the mirror of the tabulated chirality (false for amphichiral
// knots). nullopt when nothing matches or the table cannot be read. Each table is read and
// parsed once per process (per path or text) and kept. [any thread]
std::optional<std::string> identify(const Polynomial& jones, const Polynomial& alexander,
                                    const std::string& table_path_or_json, bool* mirror);
// [tests] How many times identify has read and parsed a table.
size_t knot_table_parses();

}  // namespace sb::core::knots
