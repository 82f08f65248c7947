// Exact proximity of points, segments and triangles in R^dim, 1 <= dim <= 16 (thesis 5.2,
// equations 5.2-5.6): the closest points and their distance. Only dot products are used,
// so the same code serves the 3D shadow and R^4 (and the 2D diagram).
//
// Each distance is the minimum of a convex quadratic over a product of simplices; the
// minimiser lies in the relative interior of some pair of faces, where it is the
// unconstrained minimum over their affine hulls. Every function takes the least of those
// candidates (interior solves that land inside, plus every lower-dimensional face pair),
// so parallel segments, zero-length segments and degenerate (collinear or point)
// triangles are exact too: a singular solve is skipped and its faces cover it.
//
// Points are `dim` consecutive doubles; another dim gives a NaN distance. Plain C++17 and the standard library only, so
// mode plugins link it (sb_proximity) as the host does. [any thread] No allocation.
#pragma once

#include <cstdint>

namespace sb::core {

// Closest point of segment [a, b] to p: a + t (b - a), t in [0, 1].
struct PointSegment {
  double t = 0;
  double distance = 0;
};
PointSegment closest_point_segment(const double* p, const double* a, const double* b, uint32_t dim);

// Closest points of segments [p0, p1] and [q0, q1] [5.2-5.4]: p0 + s (p1 - p0) and
// q0 + t (q1 - q0), s, t in [0, 1].
struct SegmentSegment {
  double s = 0, t = 0;
  double distance = 0;
};
SegmentSegment closest_points_segment_segment(const double* p0, const double* p1, const double* q0,
                                              const double* q1, uint32_t dim);

// Closest point of triangle (a, b, c) to p [5.5-5.6]: bary[0] a + bary[1] b + bary[2] c,
// barycentrics >= 0 summing to 1.
struct PointTriangle {
  double bary[3] = {1, 0, 0};
  double distance = 0;
};
PointTriangle closest_point_triangle(const double* p, const double* a, const double* b, const double* c,
                                     uint32_t dim);

// Distance between the closed triangles (a0, a1, a2) and (b0, b1, b2) in R^dim: vertex-
// triangle, edge-edge, edge-interior and (dim >= 4) interior-interior, the least.
double triangle_triangle_distance(const double* a0, const double* a1, const double* a2, const double* b0,
                                  const double* b1, const double* b2, uint32_t dim);

// The same distance d when d < cap, else a lower bound of it of at least cap: every
// face pair whose boxes lie min(cap, the least found so far) apart or more is passed over
// (its distance is at least that gap), the least such gap bounding the result. For callers
// that ask whether two elements are within cap, and keep a lower bound otherwise.
// dir (dim doubles), if given: the unit direction from a's point to b's at the closest
// points of the least candidate found (along it the triangles' projections lie that far
// apart; the next look at a pair that moved a little bounds it along this direction), or
// zeros when none was found or the points coincide.
double triangle_triangle_distance_below(const double* a0, const double* a1, const double* a2, const double* b0,
                                        const double* b1, const double* b2, double cap, uint32_t dim,
                                        double* dir = nullptr);

// Distance between segment [p0, p1] and triangle (a, b, c) in R^dim.
double segment_triangle_distance(const double* p0, const double* p1, const double* a, const double* b,
                                 const double* c, uint32_t dim);

}  // namespace sb::core
