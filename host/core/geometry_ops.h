// Free functions on the host's scene geometry (geometry.h): tangents, arc length, 4D
// bounding boxes and mesh topology checks. Object space, shadow units [su] throughout.
#pragma once

#include <cmath>
#include <cstddef>
#include <string>

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <glm/glm.hpp>

#include "geometry.h"

namespace sb::core {

// OpenMesh with 4D points (object space). Normals are not stored: in 4D a surface has a
// normal plane, not a normal; the shadow's normals come from projected tangents.
struct Mesh4Traits : public OpenMesh::DefaultTraits {
  typedef OpenMesh::Vec4d Point;
};
using Mesh4 = OpenMesh::TriMesh_ArrayKernelT<Mesh4Traits>;

// An axis-aligned box in R^4. Empty (min > max) until a point is added.
struct Box4 {
  glm::dvec4 min{HUGE_VAL};
  glm::dvec4 max{-HUGE_VAL};
  bool empty() const { return min.x > max.x; }
  void add(const glm::dvec4& p) {
    min = glm::min(min, p);
    max = glm::max(max, p);
  }
  // Closed boxes: touching counts. A 4D overlap implies a 3D shadow overlap (5.3.2.2).
  bool overlaps(const Box4& o) const {
    return !empty() && !o.empty() && glm::all(glm::lessThanEqual(min, o.max)) &&
           glm::all(glm::lessThanEqual(o.min, max));
  }
};

// Fills s.tangent_u / s.tangent_v (each only if empty), #V each:
//  - a (u,v) grid (grid_u * grid_v == #V, u fastest): central differences, wrapping
//    where wrap_u / wrap_v, one-sided at open edges; d/du with u from s.uv when present
//    (assumed uniform along each grid direction), else u in [0, 1] across the grid;
//  - else with s.uv (#V): per vertex, the least-squares fit p_j - p_i ~ T_u du + T_v dv
//    over the edges of incident triangles;
//  - else (or where that fit is singular: degenerate uv): two orthonormal
//    directions along the edges of the vertex's largest incident triangle, in winding
//    order, so T_u, T_v follow the face orientation.
// A vertex in no triangle gets zero tangents. Known limit: a non-grid mesh whose uv jumps
// at a seam gets poor fitted tangents next to the seam.
void estimate_tangents(Surface& s);

// After vertices moved[0..count) of s moved (same topology): the tangents of every vertex
// whose estimate (as estimate_tangents makes it) depends on a moved position, estimated
// again by that same rule, so they equal a fresh estimate of the whole surface bit for bit;
// the other vertices keep theirs (an object's exact tangents stay where nothing moved).
// On a grid the moved vertices and their grid neighbours, else every vertex of a triangle
// incident to a moved vertex. vertex_offsets / vertex_tris: per vertex v, its triangles
// vertex_tris[vertex_offsets[v], vertex_offsets[v+1]) in ascending order
// (vertex_triangle_lists). changed (cleared first) receives the vertices whose tangents
// were estimated, each once; mark is scratch of #V entries, all 0 on entry and on return.
// Nothing when s has no tangents of #V each.
void estimate_tangents_near(Surface& s, const std::vector<uint32_t>& vertex_offsets,
                            const std::vector<uint32_t>& vertex_tris, const uint32_t* moved, size_t count,
                            std::vector<uint32_t>* changed, std::vector<uint8_t>* mark);

// Fills c.arc_length (#P, cumulative from point 0, [su]). For a closed curve the closing
// segment is not included; curve_length() includes it.
void compute_arc_length(Curve& c);
// Total length [su], including the closing segment of a closed curve.
double curve_length(const Curve& c);

Box4 bounding_box4(const Surface& s);
Box4 bounding_box4(const Curve& c);

// Topology of a triangle mesh, from its index arrays alone (positions are not read).
struct MeshCheck {
  bool manifold = false;               // every edge in <= 2 triangles, every vertex one fan
  bool closed = false;                 // manifold, non-empty and no boundary edge
  bool consistently_oriented = false;  // every interior edge traversed once each way
  bool orientable = false;             // some flips of triangles make it consistent
  int euler_characteristic = 0;        // V - E + F over vertices used by valid triangles
  size_t boundary_edges = 0;           // edges in exactly one triangle
  std::string problem;                 // empty, or sentences saying what is wrong
};

// Never fails on bad input: out-of-range or repeated indices, non-manifold edges and
// vertices are reported in problem. Also builds the OpenMesh mesh (consistently
// re-oriented, when orientable) and reports any triangle OpenMesh refuses.
MeshCheck check_mesh(const Surface& s);

// s as an OpenMesh mesh: one vertex per position, triangles in order. OpenMesh refuses
// triangles that would make a complex (non-manifold or inconsistently oriented) edge or
// vertex, and the ones with bad indices are skipped; their count goes to *refused.
// OpenMesh prints a line on its error stream for each refusal.
Mesh4 to_openmesh(const Surface& s, size_t* refused = nullptr);

}  // namespace sb::core
