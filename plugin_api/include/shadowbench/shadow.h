// The shadow frame as a plugin sees it: 4D geometry plus the current view.
//
// Shadow space: positions after the SO(4) view rotation and the 4D -> 3D projection,
// in shadow units (su; the objects' own units). x right, y up, z towards the viewer,
// w the hidden 4D eye depth (z for 3D objects seen as 2D diagrams).
#pragma once

#include <cstddef>

#include "abi.h"

extern "C" {

enum SbProjection : uint32_t {
  SB_PROJECTION_ORTHOGRAPHIC = 0,  // shadow = (x', y', z'), depth = w'
  SB_PROJECTION_PERSPECTIVE = 1,   // shadow = (x', y', z') * d / (d - w'), depth = w'
};

// One scene item. Arrays are the host's, immutable, valid while the frame is.
// SbShadowView::items is an array of these, so the host hands each plugin its elements at
// the size of the plugin's own ABI minor (SB_SHADOW_ITEM_SIZE_1_0 to a 1.0 plugin): step
// through it with sb::shadow_item, which reads SbShadowView::item_stride.
struct SbShadowItem {
  uint32_t struct_size;
  uint32_t dim;                // 3 or 4 (3D points are treated as w = 0)
  uint32_t vertex_count;
  const double* positions;     // #V by 4, object space (before the view)
  uint32_t triangle_count;     // 0 for a curve
  const uint32_t* triangles;   // #F by 3
  uint32_t closed_curve;       // for curves: 1 if the last point joins the first
  // ABI 1.1:
  uint64_t item_id;            // stable, never 0 nor reused in a session (scene_edit.h)
  uint64_t geometry_version;   // this item's: bumps on every change of its geometry
  uint64_t topology_version;   // this item's: bumps when its counts or triangles change
};
#define SB_SHADOW_ITEM_SIZE_1_0 48u
#define SB_SHADOW_ITEM_SIZE_1_1 72u

struct SbShadowView {
  uint32_t struct_size;
  uint64_t generation;        // increases whenever the geometry or the view changes
  double rotation[16];        // SO(4), row-major: p' = R p
  uint32_t projection;        // SbProjection
  double eye_distance;        // d, perspective only, in su
  uint32_t item_count;
  const SbShadowItem* items;  // item_count entries, item_stride bytes apart
  // ABI 1.1:
  uint64_t geometry_generation;  // bumps when any item's geometry changes (not the view)
  uint64_t view_generation;      // bumps when the view changes (not the geometry)
  uint32_t item_stride;          // bytes between items[i] and items[i+1] (0 in a 1.0 host)
};
#define SB_SHADOW_VIEW_SIZE_1_0 176u
#define SB_SHADOW_VIEW_SIZE_1_1 200u

}  // extern "C"

namespace sb {

// Item i of view, whatever the host's stride; null past the end. Fields past the item's
// struct_size are absent (an older host): read them only when struct_size covers them.
inline const SbShadowItem* shadow_item(const SbShadowView& view, uint32_t i) {
  if (i >= view.item_count || !view.items) return nullptr;
  size_t stride = sizeof(SbShadowItem);
  if (view.struct_size >= SB_SHADOW_VIEW_SIZE_1_1 && view.item_stride) stride = view.item_stride;
  return reinterpret_cast<const SbShadowItem*>(reinterpret_cast<const char*>(view.items) + i * stride);
}

// The id of item i, or 0 when the host is older than 1.1.
inline uint64_t shadow_item_id(const SbShadowView& view, uint32_t i) {
  const SbShadowItem* it = shadow_item(view, i);
  return it && it->struct_size >= SB_SHADOW_ITEM_SIZE_1_1 ? it->item_id : 0;
}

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

// The inverse of project_point: the object-space point p4 (4 doubles) whose shadow is
// shadow3 at depth w under view. Perspective needs w < eye_distance; false otherwise.
inline bool unproject_point(const SbShadowView& view, const double* shadow3, double w, double* p4) {
  double s = 1.0;
  if (view.projection == SB_PROJECTION_PERSPECTIVE) {
    if (!(w < view.eye_distance) || view.eye_distance <= 0) return false;
    s = (view.eye_distance - w) / view.eye_distance;
  }
  const double q[4] = {shadow3[0] * s, shadow3[1] * s, shadow3[2] * s, w};
  for (int c = 0; c < 4; ++c)  // p = R^T q: the rotation's inverse is its transpose
    p4[c] = view.rotation[0 * 4 + c] * q[0] + view.rotation[1 * 4 + c] * q[1] + view.rotation[2 * 4 + c] * q[2] +
            view.rotation[3 * 4 + c] * q[3];
  return true;
}

}  // namespace sb
