// Self-intersections of triangle meshes in R^4 and of their 3D shadows.
//
// Two questions the thesis keeps apart (5.2.2, 5.3.2.2): does the surface really meet
// itself in R^4 (an embedding does not), and where does its 3D shadow pass through
// itself (the "illusory" intersections that rendering marks and sound announces).
//
// Depth convention (so4.h): the 4D eye sits at +w (perspective: at w = eye_distance),
// so the sheet with the LARGER w at a shadow double point is the NEARER one.
//
// Both searches use a uniform grid of bounding boxes (4D for the embedding check, 3D
// shadow for the curves) and skip adjacent triangles: two triangles that share a vertex
// are never tested against each other (their contact is the mesh's own connectivity).
#pragma once

#include <atomic>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "geometry.h"
#include "so4.h"

namespace sb::core {

// [SECTION] Triangle-triangle primitives in R^4

// The Euclidean distance in R^4 between the closed triangles (a0,a1,a2) and (b0,b1,b2):
// the minimum over the feature pairs (vertex-triangle, edge-edge, edge-interior,
// interior-interior), so coplanar, parallel and degenerate triangles are exact too.
double triangle_distance_r4(const glm::dvec4& a0, const glm::dvec4& a1, const glm::dvec4& a2,
                            const glm::dvec4& b0, const glm::dvec4& b1, const glm::dvec4& b2);

// True when the triangles come within tolerance [su] of each other in R^4. Two generic
// triangles in R^4 meet in an isolated point or not at all; this is the generic 4x4
// solve for the barycentrics (s1, s2, t1, t2) first, the full distance otherwise.
bool triangles_intersect_r4(const glm::dvec4& a0, const glm::dvec4& a1, const glm::dvec4& a2,
                            const glm::dvec4& b0, const glm::dvec4& b1, const glm::dvec4& b2,
                            double tolerance);

// [SECTION] Embedding check in R^4

struct EmbeddingOptions {
  // Two triangles closer than this [su] count as meeting; < 0: 1e-9 times the diagonal of
  // the 4D bounding box of everything checked.
  double tolerance = -1;
  size_t max_reported = 64;  // offending pairs kept in EmbeddingCheck::pairs
};

struct TrianglePair {
  uint32_t part_a = 0, face_a = 0;  // part: index into the surfaces given (0 for one)
  uint32_t part_b = 0, face_b = 0;
  double distance = 0;  // their 4D distance [su], <= tolerance
};

struct EmbeddingCheck {
  bool embedded = false;          // no two non-adjacent triangles meet in R^4
  size_t intersecting_pairs = 0;  // all found (pairs holds the first max_reported)
  std::vector<TrianglePair> pairs;
  size_t candidate_pairs = 0;  // pairs whose 4D boxes overlapped and were tested exactly
  double tolerance = 0;        // the tolerance used [su]
  std::string problem;         // empty, or a sentence naming the first offending pair
};

// No two triangles of s that share no vertex meet in R^4. Triangles with an index out
// of range are reported in problem, never read.
EmbeddingCheck check_embedded_r4(const Surface& s, const EmbeddingOptions& options = {});
// The union of several parts: each part as above, and no triangle of one part meets any
// triangle of another (parts are disjoint in R^4). part_a <= part_b in the pairs.
EmbeddingCheck check_embedded_r4(const std::vector<Surface>& parts, const EmbeddingOptions& options = {});

// [SECTION] Self-intersection curves of the 3D shadow

// One curve where the shadow of the surface passes through itself: a polyline of
// intersection segments of pairs of non-adjacent triangles, chained through shared mesh
// edges. Segment k runs from points[k] to points[k+1] (for a closed curve the last one
// from points.back() to points[0]), so near_face/far_face have points.size() - 1 entries
// (open) or points.size() (closed).
struct ShadowCurve {
  std::vector<glm::dvec3> points;  // shadow space [su]
  std::vector<double> near_w;      // #points: w of the nearer sheet (the larger w) [su]
  std::vector<double> far_w;       // #points: w of the farther sheet
  std::vector<uint32_t> near_face, far_face;  // per segment: triangle of each sheet
  // #points: the event there, mesh edge (x, y), x < y, crossing triangle z. One event
  // joins the two segments it ends (the two triangles on that edge against z).
  std::vector<glm::u32vec3> point_events;
  bool closed = false;
  // The smallest near_w - far_w over the points: > 0 means the sheets are apart in w all
  // along the curve (an illusory intersection); ~0 means they really meet in R^4.
  double min_depth_gap() const;
};

struct ShadowOptions {
  // Read only by the first implementation (kept in the tests as a reference), which welded
  // loose ends closer than this [su]. Segments now join through shared events alone.
  double weld_tolerance = -1;
  // Threads for the projection, the grid and the pair tests; 0: the hardware's (at most
  // 8). Meshes under 2000 triangles always use one. The result does not depend on it.
  unsigned threads = 0;
  // 8-lane (AVX2) box tests where the CPU has them; false: the 4-lane code that CPUs
  // without AVX2 run (for tests). The result does not depend on it.
  bool wide_lanes = true;
  // Set (by another thread) to abandon the computation: the pair tests stop and the
  // result is empty. The owner of a background job sets it when nobody will read it.
  const std::atomic<bool>* cancel = nullptr;
};

// The curves of the shadow of s under view, and what says whether the view is generic.
// The pair tests use exact predicates on the shadow snapped to a grid of 2^-30 of its
// size, with a symbolic perturbation that breaks every tie (a vertex on a plane, coplanar
// triangles) the same way in every test: a mesh edge crosses a triangle in both pair
// tests that share that event or in neither, so segments chain through shared events
// into closed curves and into arcs whose ends are real (the surface's boundary, or a
// branch point, where the partner pair shares a vertex and is not tested). The curves
// come in a canonical order (segments sorted by their pair of faces before chaining), the
// same for any thread count. Safe to call from several threads at once: each calling
// thread keeps its own scratch arrays between calls (about 150 bytes per triangle of the
// largest surface it has seen, freed when that thread ends), so a view change allocates
// almost nothing.
struct ShadowDoubleCurves {
  std::vector<ShadowCurve> curves;
  // Pairs of non-adjacent triangles on one plane of the shadow (within 1e-8 of its size)
  // that overlap there: the shadow covers a region twice, so the view is not generic and
  // the curves found there are the perturbation's, not the surface's.
  size_t coincident_pairs = 0;
  size_t candidate_pairs = 0;  // pairs whose boxes overlapped and were tested exactly
};
ShadowDoubleCurves shadow_double_curves(const Surface& s, const View4& view, const ShadowOptions& options = {});

// shadow_double_curves(s, view, options).curves.
std::vector<ShadowCurve> shadow_self_intersections(const Surface& s, const View4& view,
                                                   const ShadowOptions& options = {});

}  // namespace sb::core
