// knot_builder: a smooth closed curve in R^3 for every component of a knot or link
// diagram given by its PD code, whose top view (looking down -z) is that diagram.
//
// How: the PD code's counterclockwise slot order is a rotation system, so the diagram's
// faces follow; the 4-valent graph, each edge cut in three and each face given a centre
// vertex, is a planar triangulation, laid out by Tutte's barycentric embedding with the
// largest face outside (a planar straight-line drawing for 3-connected graphs). The
// drawing is then relaxed in the plane by a force model whose every step is too short to
// let a vertex reach an edge (PrEd, Bertault 1999), so no crossing is made or lost; the
// over-strand is lifted by a smooth bump at each crossing. Standard library only.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sb::knots {

struct BuiltLink {
  std::vector<std::vector<double>> components;  // x0 y0 z0 x1 y1 z1 ... per closed curve (last != first)
  uint32_t crossings = 0;
};

// pd: one tuple per crossing, edge labels in counterclockwise order from the incoming
// under-strand (slots 0 -> 2 are the under-strand), each label used exactly twice. The
// curves fit in about [-1.5, 1.5]^2 x [-0.4, 0.4], about `points` points in all (at
// least 16 per component). unknots: extra crossingless components (circles). False and
// *error (a sentence) when the tuples are not a planar 4-valent diagram.
bool build_from_pd(const std::vector<std::array<int, 4>>& pd, uint32_t unknots, uint32_t points, BuiltLink* out,
                   std::string* error);

}  // namespace sb::knots
