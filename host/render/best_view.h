// Choosing a good view (thesis 3.3.4): the knot viewpoint quality [3.5] maximised over
// 3D rotations of the shadow, the view that maximises the projected area of a chosen
// neighbourhood of a surface, and a smooth animation between two SO(4) views.
//
// Supports:
//   - knot_view_quality: I = sum_i (L_i/L_t log(L_i/L_t) + V(i)) [3.5]
//   - strand_separation: how far apart the diagram's strands run, in [0, 1]
//   - best_knot_view: a global search (Fibonacci-sphere view directions, then hill climbing
//     from the best few) of [3.5] per segment plus the strand separation
//   - best_area_view: shadow area of a face set maximised over SO(4)
//   - ViewAnimation: ease-in-out, in SO(4) at every step
// Limits:
//   - the projected *length* of a touched curve neighbourhood (3.3.4): not yet
//
// Pure math on plain data, no GL. Threads: any.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/geometry.h"
#include "core/so4.h"

namespace sb::render {

// [3.5] on the screen-plane projection (shadow x, y; the viewer on +z) of closed or open
// curves. L_i: projected length of segment i; L_t: total length of the curves in the 3D
// shadow; V(i) = -1 when segment i crosses a non-adjacent segment in the projection, else +1.
struct KnotViewQuality {
  double value = 0;        // I
  double entropy = 0;      // sum L_i/L_t log(L_i/L_t) (<= 0)
  int segments = 0;
  int crossed_segments = 0;
};
// O(n^2) in the segment count per evaluation (fine for knots of a few hundred points).
KnotViewQuality knot_view_quality(const std::vector<const core::Curve*>& curves,
                                  const core::View4& view);

// How far apart the strands of the screen-plane diagram run, in [0, 1]: the mean over
// segments of min(1, d_i / delta), d_i the distance from segment i's midpoint to the
// nearest midpoint of the curves that is more than 2 delta away along its own curve (any
// point of another curve counts), delta = a quarter of the curves' RMS radius about their
// centroid in the 3D shadow (rotation invariant). 1: no two strands closer than delta
// anywhere but at crossings; a view in which strands run close together, or an edge-on
// view folding a curve back on itself, scores lower.
double strand_separation(const std::vector<const core::Curve*>& curves, const core::View4& view);

struct BestViewOptions {
  int samples = 160;              // view directions on the hemisphere (I(d) = I(-d))
  int starts = 6;                 // the best samples refined by hill climbing (to ~1 degree)
  int refine_iterations = 60;     // hill-climbing steps per start
  double initial_step_rad = 0.15; // first refinement step, halved when nothing improves
  double min_step_rad = 1e-3;
  double separation_weight = 1.0; // score = I / segments + weight * strand_separation
  int max_search_segments = 160;  // the search scores curves resampled to at most this many
  std::atomic<float>* progress = nullptr;  // when given: raised towards 1 as the search goes
};

struct BestView {
  glm::dmat4 rotation{1.0};  // the target View4::rotation
  double quality = 0;        // at the target: I [3.5] (curves) or the shadow area [su^2]
  double start_quality = 0;  // the same at the current view
  double score = 0;          // what the search maximised, at the target (areas: = quality)
  double start_score = 0;    // the same at the current view
  int evaluations = 0;
};

// Rotations of the 3D shadow (acting on x, y, z after current.rotation; w untouched), so
// the knot keeps its 4D placement: target = E(R3) * current.rotation. The score is
// I / segments + separation_weight * strand_separation, so the view has few crossed
// segments and strands well apart (a closed braid: seen along its axis). Never worse
// than the current view by that score on the full curves.
BestView best_knot_view(const std::vector<const core::Curve*>& curves, const core::View4& current,
                        const BestViewOptions& options = {});

// Faces of s with a vertex within radius [su] of centre (object space, 4D).
std::vector<uint32_t> faces_near(const core::Surface& s, const glm::dvec4& centre, double radius);
// Total area [su^2] of the faces' 3D shadows under view.
double shadow_area(const core::Surface& s, const std::vector<uint32_t>& faces, const core::View4& view);
// The SO(4) rotation maximising shadow_area of faces (hill climbing over the six plane
// rotations from the current view and from deterministic samples). Never worse than current.
BestView best_area_view(const core::Surface& s, const std::vector<uint32_t>& faces,
                        const core::View4& current, const BestViewOptions& options = {});

// Smoothly from one SO(4) view to another: R(s) = so4_from_angles(e(s) a) * from, where
// a = angles_from_so4(to * from^T) and e is a smoothstep ease-in-out. Each step is a
// product of plane rotations, so it is in SO(4) exactly (up to rounding, which
// reorthonormalize removes); R(0) = from, R(1) = to.
class ViewAnimation {
 public:
  void start(const glm::dmat4& from, const glm::dmat4& to, double duration_s);
  // The rotation at time t_s after start (clamped to the end).
  glm::dmat4 at(double t_s) const;
  bool done(double t_s) const { return t_s >= duration_s_; }
  const glm::dmat4& target() const { return to_; }

 private:
  glm::dmat4 from_{1.0}, to_{1.0};
  std::array<double, 6> angles_{};
  double duration_s_ = 0;
};

}  // namespace sb::render
