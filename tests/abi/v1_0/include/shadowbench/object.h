// Object plugins: a curve or surface in R^3 or R^4, built from parameters.
#pragma once

#include "abi.h"
#include "params.h"

#define SB_INTERFACE_OBJECT "sb.object.v1"

extern "C" {

enum SbSurfaceFlags : uint32_t {
  SB_SURFACE_WRAP_U = 1u << 0,      // the (u,v) grid closes up in u
  SB_SURFACE_WRAP_V = 1u << 1,      // ... and in v
  SB_SURFACE_CLOSED = 1u << 2,      // no boundary edges
  SB_SURFACE_ORIENTABLE = 1u << 3,  // triangles are consistently oriented
  SB_SURFACE_EMBEDDED = 1u << 4,    // claimed free of self-intersection in R^dim
};

// A triangle mesh. Arrays are row-major (#V by dim, #F by 3) and stay owned by the
// plugin; the host copies them during add_surface.
struct SbSurface {
  uint32_t struct_size;
  const char* name;           // part name within the object, e.g. "sphere 2"; may be null
  uint32_t dim;               // 3 or 4
  uint32_t vertex_count;      // #V
  const double* positions;    // #V by dim
  const double* uv;           // #V by 2 surface parameters, or null
  const double* tangent_u;    // #V by dim, d position / du, or null (the host estimates)
  const double* tangent_v;    // #V by dim, d position / dv, or null
  uint32_t triangle_count;    // #F
  const uint32_t* triangles;  // #F by 3 vertex indices, counter-clockwise in (u,v)
  uint32_t grid_u;            // when the vertices form a grid_u by grid_v grid (u fastest), else 0
  uint32_t grid_v;
  uint32_t flags;             // SbSurfaceFlags
  int32_t euler_characteristic;  // the expected V - E + F, for checks; INT32_MIN if unknown
};

// A polyline: a knot component, a string in R^4.
struct SbCurve {
  uint32_t struct_size;
  const char* name;          // component name, may be null
  uint32_t dim;              // 3 or 4
  uint32_t point_count;
  const double* positions;   // point_count by dim
  const double* arc_length;  // point_count cumulative arc length from point 0, or null
  uint32_t closed;           // 1: the last point joins the first
};

}  // extern "C"

namespace sb {

// Implemented by the host; valid only during IObject::build.
class IGeometrySink {
 public:
  // [main, inside build] Adds one part; data is copied before return.
  virtual int32_t add_surface(const SbSurface* surface) noexcept = 0;
  virtual int32_t add_curve(const SbCurve* curve) noexcept = 0;

 protected:
  ~IGeometrySink() = default;
};

class IObject {
 public:
  // [main] Frees the instance; no call follows.
  virtual void destroy() noexcept = 0;
  // [main] An optional newer interface by id, or null. Valid until destroy.
  virtual void* query_interface(const char* id) noexcept = 0;
  // [main] The parameters, or null when there are none. Valid until destroy.
  virtual IParameters* parameters() noexcept = 0;
  // [main] Emits the whole geometry for the current parameters through sink (one or
  // more add_surface / add_curve calls). Called after creation and after any change of
  // a parameter flagged SB_PARAM_REBUILD.
  virtual int32_t build(IGeometrySink* sink) noexcept = 0;

 protected:
  ~IObject() = default;
};

}  // namespace sb
