// The shadow_edit mode's geometry, without the ABI (so tests drive it directly): which
// vertices follow a grabbed one and how much, and the checks that refuse a drag which
// would change the knot type of a curve or make a surface meet itself in R^4.
//
// Falloff (smooth, C1): w(d) = (1 - (d/R)^2)^2 for d < R, else 0; w(0) = 1. For curves d
// is the arc length along the curve from the grabbed point; for surfaces the number of
// mesh rings (edges) from the grabbed vertex, R = rings + 1.
//
// Both checks are the exact no-passage rule of core/bead_relax.h: every point of an
// element moves at most M (the largest move of its vertices), so two elements whose
// distance before plus after exceeds their M's sum never met while moving linearly.
#pragma once

#include <cstdint>
#include <vector>

#include "core/bead_relax.h"

namespace sb::shadow_edit {

double falloff(double d, double radius);

// Vertices that move with a grab, and how much (weight in (0, 1]; the grabbed one first
// with weight 1).
struct Neighbourhood {
  std::vector<uint32_t> indices;
  std::vector<double> weights;
};

// pts: n points of dim doubles; radius: arc length [su] (<= 0: the grabbed point alone).
Neighbourhood curve_neighbourhood(const std::vector<double>& pts, uint32_t dim, bool closed, uint32_t grabbed,
                                  double radius);

// Vertex adjacency of a triangle mesh (from its #F by 3 triangles), for ring falloff.
std::vector<std::vector<uint32_t>> vertex_neighbours(uint32_t vertex_count, const std::vector<uint32_t>& triangles);
Neighbourhood surface_neighbourhood(const std::vector<std::vector<uint32_t>>& adjacency, uint32_t grabbed,
                                    uint32_t rings);

// A curve being edited: a drag moves the neighbourhood by weight * delta (object space,
// dim doubles); with preserve_type a drag that would pass a strand through another or
// bring non-adjacent segments within bead_radius is refused (nothing moves). The check
// (core::EditableChain) keeps its broad phase between drags, so a drag costs its window,
// not the curve, and allocates nothing once warm.
class CurveEditor {
 public:
  CurveEditor(uint32_t dim, bool closed, std::vector<double> points, double bead_radius);
  bool drag(uint32_t grabbed, const double* delta, double radius, bool preserve_type);
  const std::vector<double>& points() const { return chain_.points(); }
  void set_points(std::vector<double> p) { chain_.reset(dim_, closed_, std::move(p), bead_radius_); }
  uint32_t refused() const { return refused_; }
  uint32_t grid_builds() const { return chain_.grid_builds(); }

 private:
  uint32_t dim_;
  bool closed_;
  double bead_radius_;
  core::EditableChain chain_;
  Neighbourhood nb_;
  std::vector<double> moved_to_;
  uint32_t refused_ = 0;
};

// A surface in R^4 being edited (positions #V by 4, triangles #F by 3). With
// preserve_embedding a drag is refused when a moved triangle would pass through, or come
// within gap of, a triangle sharing no vertex with it. Candidates come from a grid of
// triangle centroids kept between drags (the first three coordinates bound 4D distance;
// rebuilt only when the centroids have drifted past its slack, as in core::EditableChain),
// so a drag costs the neighbourhood, not the mesh, and allocates nothing once warm. A mesh
// with an index out of range or a non-finite coordinate refuses every checked drag.
class SurfaceEditor {
 public:
  SurfaceEditor(std::vector<double> positions4, std::vector<uint32_t> triangles, double gap);
  bool drag(uint32_t grabbed, const double* delta4, uint32_t rings, bool preserve_embedding);
  const std::vector<double>& positions() const { return pos_; }
  const std::vector<uint32_t>& triangles() const { return tri_; }
  uint32_t refused() const { return refused_; }
  uint64_t pairs_tested() const { return pairs_tested_; }
  uint32_t grid_builds() const { return grid_builds_; }

 private:
  bool allowed();  // trial_ against pos_ for the triangles around nb_
  void update_triangle(uint32_t f);  // its centroid and radius from pos_
  std::vector<double> pos_, trial_;  // trial_ equals pos_ between drags
  std::vector<uint32_t> tri_;
  std::vector<std::vector<uint32_t>> adj_, vertex_tris_;
  double gap_;
  bool valid_ = true;
  uint32_t refused_ = 0, grid_builds_ = 0, drags_since_build_ = 0;
  uint64_t pairs_tested_ = 0;
  Neighbourhood nb_;
  std::vector<uint32_t> ring_of_, mark_, moved_;
  std::vector<double> tmove_, centres_, built_centres_, rad_;  // per triangle
  uint32_t stamp_ = 0;
  core::HashGrid grid_;
  bool grid_valid_ = false;
  double grid_cell_ = 0, drift_ = 0, max_rad_ = 0;
};

}  // namespace sb::shadow_edit
