#include "colourings.h"

#include <algorithm>
#include <climits>

#include "core/union_find.h"

namespace sb::core::knots {

DiagramArcs diagram_arcs(const KnotDiagram& d) {
  DiagramArcs a;
  const size_t n = d.pd_tuples.size();
  const size_t edges = 2 * n;
  for (const auto& t : d.pd_tuples)
    for (int e : t)
      if (e < 1 || size_t(e) > edges) return {};
  // Arcs: PD edges joined through each over-passage (slots 1 and 3). Components: also
  // through the under-passage (slots 0 and 2).
  UnionFind arc(edges + 1), comp(edges + 1);
  for (const auto& t : d.pd_tuples) {
    arc.unite(uint32_t(t[1]), uint32_t(t[3]));
    comp.unite(uint32_t(t[1]), uint32_t(t[3]));
    comp.unite(uint32_t(t[0]), uint32_t(t[2]));
  }
  a.arc_of_edge.assign(edges + 1, UINT32_MAX);
  std::vector<uint32_t> id(edges + 1, UINT32_MAX);
  size_t pd_components = 0;
  for (size_t e = 1; e <= edges; ++e) {
    uint32_t& r = id[arc.find(uint32_t(e))];
    if (r == UINT32_MAX) r = a.count++;
    a.arc_of_edge[e] = r;
    pd_components += comp.find(uint32_t(e)) == e;
  }
  std::vector<uint32_t> piece_id(edges + 1, UINT32_MAX);
  uint32_t pieces = 0;
  a.piece_of_arc.assign(a.count, 0);
  for (size_t e = 1; e <= edges; ++e) {
    uint32_t& p = piece_id[comp.find(uint32_t(e))];
    if (p == UINT32_MAX) p = pieces++;
    a.piece_of_arc[a.arc_of_edge[e]] = p;
  }
  for (const auto& t : d.pd_tuples)
    a.relations.push_back({a.arc_of_edge[size_t(t[1])], a.arc_of_edge[size_t(t[0])], a.arc_of_edge[size_t(t[2])]});
  // Components without crossings: one arc each, in component order where passages say
  // which they are (an analysed view), else after the others.
  a.free_arc.assign(d.components, UINT32_MAX);
  const size_t free = d.components > pd_components ? d.components - pd_components : 0;
  size_t given = 0;
  if (d.passages.size() == d.components)
    for (uint32_t c = 0; c < d.components && given < free; ++c)
      if (d.passages[c].empty()) a.free_arc[c] = a.count + uint32_t(given++);
  a.count += uint32_t(free);
  for (size_t i = 0; i < free; ++i) a.piece_of_arc.push_back(pieces++);
  return a;
}

KnotColourings knot_colourings(const KnotDiagram& d) {
  KnotColourings k;
  if (d.pd_tuples.size() != d.crossings.size()) {
    k.problem = "an open curve's diagram has no knot type (no codes)";
    return k;
  }
  k.arcs = diagram_arcs(d);
  if (k.arcs.count == 0 && !d.pd_tuples.empty()) {
    k.problem = "the PD tuples are not a diagram's";
    return k;
  }
  k.components = d.components;
  k.colourings = fox_colourings_3_5_7(k.arcs.relations, k.arcs.count, k.arcs.piece_of_arc);
  return k;
}

std::vector<uint32_t> segment_arcs(const KnotDiagram& d, const DiagramArcs& arcs, uint32_t component,
                                   size_t segments) {
  if (component >= d.components || component >= d.passages.size() || component >= arcs.free_arc.size()) return {};
  const std::vector<Passage>& ps = d.passages[component];
  if (ps.empty()) {
    if (arcs.free_arc[component] == UINT32_MAX) return {};
    return std::vector<uint32_t>(segments, arcs.free_arc[component]);
  }
  // The PD edge entering passage i of this component is first + i (analyse's labelling);
  // the edge leaving its last passage is first again.
  size_t first = 1;
  for (uint32_t c = 0; c < component; ++c) first += d.passages[c].size();
  std::vector<double> at(ps.size());  // each passage's place along the component: segment + t
  for (size_t i = 0; i < ps.size(); ++i) {
    if (ps[i].crossing < 1 || ps[i].crossing > d.crossings.size()) return {};
    const Crossing& x = d.crossings[ps[i].crossing - 1];
    at[i] = ps[i].over ? x.over_segment + x.over_t : x.under_segment + x.under_t;
  }
  std::vector<uint32_t> out(segments);
  size_t i = 0;  // passages before the segment's middle
  for (size_t s = 0; s < segments; ++s) {
    while (i < at.size() && at[i] < double(s) + 0.5) ++i;
    const size_t edge = first + (i % ps.size());
    if (edge >= arcs.arc_of_edge.size()) return {};
    out[s] = arcs.arc_of_edge[edge];
  }
  return out;
}

const FoxColourings* KnotColourings::to_paint() const {
  if (!has_colourings()) return nullptr;
  for (const FoxColourings& f : colourings)
    if (f.dimension > int(std::max(components, 1u)) && !f.example.empty()) return &f;
  return nullptr;
}

std::vector<std::vector<glm::vec3>> colouring_segment_colours(const KnotDiagram& d, const KnotColourings& k,
                                                              const std::vector<const Curve*>& curves, int* n_used) {
  const FoxColourings* f = k.to_paint();
  if (!f || f->example.size() != k.arcs.count || curves.size() != d.components) return {};
  std::vector<std::vector<glm::vec3>> out(curves.size());
  for (size_t i = 0; i < curves.size(); ++i) {
    if (!curves[i]) return {};
    const size_t n = curves[i]->positions.size();
    const size_t segments = n < 2 ? 0 : (curves[i]->closed ? n : n - 1);
    const std::vector<uint32_t> arcs = segment_arcs(d, k.arcs, uint32_t(i), segments);
    if (arcs.size() != segments) return {};
    out[i].reserve(segments);
    for (uint32_t arc : arcs) out[i].push_back(fox_colour(f->example[arc], f->n));
  }
  if (n_used) *n_used = f->n;
  return out;
}

}  // namespace sb::core::knots
