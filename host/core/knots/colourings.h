// The arcs of a knot or link diagram and its Fox n-colourings (n = 3, 5, 7): one colour per
// arc, 2 c(over) = c(under in) + c(under out) at every crossing (fox_colourings.h). The
// count of n-colourings is an invariant of the knot or link (n^(1 + nullity), and for a
// knot n divides the determinant exactly when the count exceeds n); the colouring itself
// is the current diagram's, and the colouring mode paints it on the curve.
//
// An arc runs along the over-strands from one under-passage to the next. Arcs are read
// from the PD tuples (an arc is a class of PD edges joined through over-passages), so a
// typed-in code (diagram_from_pd) and an analysed view give the same generators; a
// component without crossings is one arc of its own.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/fox_colourings.h"
#include "knot_diagram.h"

namespace sb::core::knots {

struct DiagramArcs {
  uint32_t count = 0;                  // arcs, one per crossing-free component included
  std::vector<uint32_t> arc_of_edge;   // per PD edge label (1-based; [0] unused)
  std::vector<FoxRelation> relations;  // per crossing (KnotDiagram::crossings order): over, under in, under out
  std::vector<uint32_t> free_arc;      // per component: its arc when it has no crossing, else UINT32_MAX
  std::vector<uint32_t> piece_of_arc;  // per arc: its component, numbered 0.. in order of first arc
};

struct KnotColourings {
  DiagramArcs arcs;
  std::vector<FoxColourings> colourings;  // n = 3, 5, 7; each example gives one colour per arc
  std::string problem;                    // why there are none (empty when there are)
  uint32_t components = 0;                // the diagram's
  bool has_colourings() const { return problem.empty() && !colourings.empty(); }
  // The colouring the colouring mode paints: the first (smallest n) with more colourings
  // than the unlink of as many components has (n^components; for a knot, more than the n
  // constant ones), which proves the knot or link non-trivial; null when there is none.
  // (A colouring that merely varies along a component proves nothing for a link: an unlink
  // drawn with crossings has those too.)
  const FoxColourings* to_paint() const;
};

// The arcs of d and their relations; empty (count 0) when d's PD tuples are not a diagram's.
DiagramArcs diagram_arcs(const KnotDiagram& d);

// The colourings of d; each example is not constant on some component where there is one
// (one colour per component is the unlink's). An open curve's diagram (crossings but no
// codes) has none.
KnotColourings knot_colourings(const KnotDiagram& d);

// Per segment of component `component` of an analysed diagram (segment i joins the curve's
// points i and i + 1, as analyse numbers them; `segments` of them), the arc it lies on: a
// segment holding an under-passage is given to the arc its larger part belongs to.
// Empty when the diagram has no passages for that component (a typed-in code).
std::vector<uint32_t> segment_arcs(const KnotDiagram& d, const DiagramArcs& arcs, uint32_t component,
                                   size_t segments);

// Per curve (the diagram's components, in order), per drawn segment (a closed curve of n
// points has n, an open one n - 1), the colour (fox_colour) of its arc in k.to_paint();
// empty when there is none or the arcs cannot be placed on the curves. *n_used: its n.
// The colouring mode paints these.
std::vector<std::vector<glm::vec3>> colouring_segment_colours(const KnotDiagram& d, const KnotColourings& k,
                                                              const std::vector<const Curve*>& curves,
                                                              int* n_used = nullptr);

}  // namespace sb::core::knots
