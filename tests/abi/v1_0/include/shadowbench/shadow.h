// The shadow frame as a plugin sees it: 4D geometry plus the current view.
//
// Shadow space: positions after the SO(4) view rotation and the 4D -> 3D projection,
// in shadow units (su; the objects' own units). x right, y up, z towards the viewer,
// w the hidden 4D eye depth (z for 3D objects seen as 2D diagrams).
#pragma once

#include "abi.h"

extern "C" {

enum SbProjection : uint32_t {
  SB_PROJECTION_ORTHOGRAPHIC = 0,  // shadow = (x', y', z'), depth = w'
  SB_PROJECTION_PERSPECTIVE = 1,   // shadow = (x', y', z') * d / (d - w'), depth = w'
};

// One scene item. Arrays are the host's, immutable, valid while the frame is.
struct SbShadowItem {
  uint32_t struct_size;
  uint32_t dim;                // 3 or 4 (3D points are treated as w = 0)
  uint32_t vertex_count;
  const double* positions;     // #V by 4, object space (before the view)
  uint32_t triangle_count;     // 0 for a curve
  const uint32_t* triangles;   // #F by 3
  uint32_t closed_curve;       // for curves: 1 if the last point joins the first
};

struct SbShadowView {
  uint32_t struct_size;
  uint64_t generation;        // increases whenever the geometry or the view changes
  double rotation[16];        // SO(4), row-major: p' = R p
  uint32_t projection;        // SbProjection
  double eye_distance;        // d, perspective only, in su
  uint32_t item_count;
  const SbShadowItem* items;  // item_count entries
};

}  // extern "C"

namespace sb {

// Projects p (4 doubles, object space) under view: out3 = shadow position, *w = depth.
inline void project_point(const SbShadowView& view, const double* p, double* out3, double* w) {
  double q[4];
  for (int r = 0; r < 4; ++r) {
    q[r] = view.rotation[r * 4 + 0] * p[0] + view.rotation[r * 4 + 1] * p[1] +
           view.rotation[r * 4 + 2] * p[2] + view.rotation[r * 4 + 3] * p[3];
  }
  double s = 1.0;
  if (view.projection == SB_PROJECTION_PERSPECTIVE) s = view.eye_distance / (view.eye_distance - q[3]);
  out3[0] = q[0] * s;
  out3[1] = q[1] * s;
  out3[2] = q[2] * s;
  *w = q[3];
}

}  // namespace sb
