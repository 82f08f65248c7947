// The shadow index: per surface, triangle adjacency and a 4D BVH over the triangles; per
// curve, the same BVH over segments. Built ONCE per geometry in object space, so one index
// answers shadow-space queries under every SO(4) view: each node's 4D box is mapped into
// shadow space conservatively (orthographic: centre' = R c, half' = |R| h over the first
// three rows of R; perspective: interval arithmetic on x' d / (d - w'), or "unbounded"
// when the box reaches the eye). Queries never allocate (a fixed traversal stack).
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "geometry.h"
#include "so4.h"

namespace sb::core {

constexpr uint32_t kNoNeighbor = 0xFFFFFFFFu;

// A BVH node: 4D box as centre and half extent. Leaf when count > 0: primitives
// order[first, first + count). Internal: left child = this + 1, right child = first.
struct BvhNode {
  double centre[4];
  double half[4];
  uint32_t first = 0;
  uint32_t count = 0;
};

// A surface tree's leaves by their vertices: the leaf over order[first, first + count) has
// the distinct vertices of its triangles in ids[3 first, 3 (first + count)), kNoVertex
// after the last when fewer. A refit boxes a leaf from these (about half the vertex loads
// of its triangles', and no triangle read): the build's triangles, so a refit is for the
// same triangles (as the adjacency it keeps is).
constexpr uint32_t kNoVertex = 0xFFFFFFFFu;
struct LeafVertices {
  std::vector<uint32_t> ids;  // 3 per primitive
  uint32_t top = 0;           // the largest id: a refit's range check without a pass
};

struct Bvh4 {
  std::vector<BvhNode> nodes;   // nodes[0] is the root (empty when no primitive)
  // Per node, the box in float (centre[4], half[4]), rounded outwards: half the bytes and
  // four lanes per SSE op for the orthographic points_within traversal.
  // Written as each node is made (no pass of its own); holds at least nodes.size() nodes.
  std::shared_ptr<float[]> boxf;
  std::vector<uint32_t> order;  // primitive ids in leaf order
  uint32_t depth = 0;           // the deepest leaf (root = 1)
  // A surface's tree only (null otherwise); never changes, so copies share it.
  std::shared_ptr<const LeafVertices> leaf_vertices;

  // A large tree's arrays go back, when it dies, to the memory the next build takes (see
  // build_surface_index): their pages are mapped already.
  Bvh4() = default;
  Bvh4(const Bvh4&) = default;
  Bvh4(Bvh4&&) = default;
  Bvh4& operator=(const Bvh4&) = default;
  Bvh4& operator=(Bvh4&&) = default;
  ~Bvh4();
};

// Builds from per-primitive 4D boxes (lo, hi), sorting the centroids along a 4D Morton
// curve (radix sort) and splitting at the highest differing code bit; leaves of <= 4.
Bvh4 build_bvh4(const std::vector<glm::dvec4>& lo, const std::vector<glm::dvec4>& hi);

// The tree's shape, for partial refits: each node's parent (the root's is itself) and the
// leaf each primitive lies in. Depends on the tree only, so copies of one tree share it.
struct BvhLinks {
  std::vector<uint32_t> parent;   // per node
  std::vector<uint32_t> leaf_of;  // per primitive
};
// Per vertex v, the triangles tris[offsets[v], offsets[v+1]) that use it.
struct VertexTriangles {
  std::vector<uint32_t> offsets;  // #V + 1
  std::vector<uint32_t> tris;     // 3 #F
};

struct SurfaceIndex {
  SurfaceIndex() = default;
  SurfaceIndex(const SurfaceIndex&) = default;
  SurfaceIndex(SurfaceIndex&&) = default;
  SurfaceIndex& operator=(const SurfaceIndex&) = default;
  SurfaceIndex& operator=(SurfaceIndex&&) = default;
  ~SurfaceIndex();  // neighbors goes back as Bvh4's arrays do
  Bvh4 bvh;
  std::vector<glm::u32vec3> neighbors;  // #F: across edges (v0,v1), (v1,v2), (v2,v0); kNoNeighbor at a boundary
  // Measured, for the bench and logs. Meshes of >= 200k triangles build the adjacency on a
  // second thread, so total < bvh + adjacency there.
  double build_ms_bvh = 0, build_ms_adjacency = 0, build_ms_total = 0;
  // For partial refits (refit_surface_index_partial), made on the first and shared by the
  // refits of one topology; null until then.
  std::shared_ptr<const BvhLinks> links;
  std::shared_ptr<const VertexTriangles> vertex_triangles;
};

struct CurveIndex {
  Bvh4 bvh;  // over segments i = (i, i+1 mod n)
  uint32_t segment_count = 0;
};

// Triangle neighbours across each edge (edges shared by more than two triangles: the first
// two are paired, the rest count as boundary). Vertex-triangle fans, O(F x valence).
std::vector<glm::u32vec3> triangle_adjacency(const Surface& s);
// A large mesh's build (and its adjacency) takes its arrays and scratch from the memory of
// indexes freed before it (up to kRecycledBytesMax kept; never the haptic thread's to
// free: frames die on the main thread): a fresh page costs a fault each, 7 us here on a
// loaded machine (0.7 s for the ~100 MB of a 1M-triangle index), a recycled one nothing.
SurfaceIndex build_surface_index(const Surface& s);
constexpr size_t kRecycledBytesMax = size_t(512) << 20;
// [tests] Bytes kept for the next build now.
size_t recycled_index_bytes();
CurveIndex build_curve_index(const Curve& c);

// Same topology, new positions: every box again, the tree and the adjacency kept (a
// refit, several times cheaper than a build; the tree is as good as the positions stay
// near the ones it was built for): one flat pass over the nodes from the last back, a
// leaf from its vertices (idx.bvh.leaf_vertices: s's triangles must be the ones idx was
// built for), an internal node from its children's stored boxes; allocates nothing (but
// the leaf vertices, once, for a tree that lacks them).
// False, idx unchanged, when s's topology is not idx's (triangle count, or a vertex index
// past s's vertices).
bool refit_surface_index(SurfaceIndex& idx, const Surface& s);
bool refit_curve_index(CurveIndex& idx, const Curve& c);
// A deep copy (the float boxes are shared otherwise), to refit without touching b.
Bvh4 copy_bvh4(const Bvh4& b);
std::shared_ptr<const BvhLinks> bvh_links(const Bvh4& b);
// A partial refit after moving some vertices of s (same topology as idx): only the leaves
// holding a triangle of a moved vertex are boxed again, then their ancestors from their
// children's boxes, up to the root: O(moved x depth) nodes, not every node. The result
// bounds every triangle as a full refit's does (each level keeps its slack, which does
// not grow with repeated refits). links: bvh_links(idx.bvh); vertex_triangles:
// vertex_triangle_lists(s). False, idx unchanged, when s's topology is not idx's or an
// index is out of range.
std::shared_ptr<const VertexTriangles> vertex_triangle_lists(const Surface& s);
bool refit_surface_index_partial(SurfaceIndex& idx, const Surface& s, const BvhLinks& links,
                                 const VertexTriangles& vertex_triangles, const uint32_t* moved, size_t moved_count);
// What a partial refit works in, kept between refits of one tree so that they allocate
// nothing once it has grown: a per-node mark (a node is visited once per refit) and the
// nodes to box again. The boxes equal a full refit's bit for bit, when the index's other
// boxes were themselves made by a refit (a fresh build's internal boxes are a hair tighter).
struct RefitScratch {
  std::vector<uint32_t> mark;  // per node: the last refit that visited it
  std::vector<uint32_t> dirty;
  uint32_t round = 0;
};
bool refit_surface_index_partial(SurfaceIndex& idx, const Surface& s, const BvhLinks& links,
                                 const VertexTriangles& vertex_triangles, const uint32_t* moved, size_t moved_count,
                                 RefitScratch& scratch);

// [main] The index of s, built on first request and shared while s lives (a cache keyed by
// the surface; safe from any non-haptic thread).
std::shared_ptr<const SurfaceIndex> surface_index_for(const std::shared_ptr<const Surface>& s);
std::shared_ptr<const CurveIndex> curve_index_for(const std::shared_ptr<const Curve>& c);
// [main] Records idx (a refit of an older index) as s's, so the cache does not build one.
void adopt_surface_index(const std::shared_ptr<const Surface>& s, std::shared_ptr<const SurfaceIndex> idx);
void adopt_curve_index(const std::shared_ptr<const Curve>& c, std::shared_ptr<const CurveIndex> idx);

// [SECTION] Queries (no allocation)

// The shadow-space view a query runs under: the first three rows of R, |R|, and w.
struct QueryView {
  double r[4][4];
  double abs_r[4][4];
  // The same by column (col[k][row]): the traversal's box test runs two rows per SSE2 op.
  alignas(16) double col[4][4];
  alignas(16) double abs_col[4][4];
  alignas(16) float colf[4][4];      // col in float, row 3 zeroed (shadow x, y, z only)
  alignas(16) float abs_colf[4][4];
  alignas(16) float rowf[3][4];      // rows 0..2 of R in float
  bool perspective = false;
  double eye = 5.0;
};
QueryView make_query_view(const double* rotation_row_major16, bool perspective, double eye_distance);
QueryView make_query_view(const View4& view);

// Shadow position and w of p under the view.
void project_q(const QueryView& v, const double* p4, double* out3, double* w);

// A surface's shadow under one view, for the queries: the projected vertices (x, y, z, w
// each, exactly project_q's) and per BVH node of idx the exact box of its triangles'
// shadow: x, y, z, w lows, then highs (8 floats a node, rounded outwards). Much tighter
// than the 4D boxes mapped into the shadow, which bound every view at once; O(vertices +
// nodes), so a frame computes it once for its view. Empty when some vertex is at or
// behind a perspective eye (or not finite).
struct ViewShadow {
  std::vector<double> vertices;  // 4 per vertex
  std::vector<float> node_boxes;  // 8 per node
  bool empty() const { return node_boxes.empty(); }
};
ViewShadow view_shadow(const Surface& s, const SurfaceIndex& idx, const QueryView& v);

// The closest point of triangle (a, b, c) to p in 3D: barycentrics out (sum 1). The
// sticky mode, which cannot link the host, computes it with the same code
// (plugins/shared/closest_point.h).
void closest_on_triangle(const double* p, const double* a, const double* b, const double* c, double* bary3);
// The closest point of segment (a, b) to p: parameter in [0, 1].
double closest_on_segment(const double* p, const double* a, const double* b);

struct IndexHit {
  uint32_t element = kNoNeighbor;
  double bary[3] = {0, 0, 0};
  double position[3] = {0, 0, 0};
  double w = 0;
  double distance = 0;
};

// Lower bound of the shadow distance from p to anything inside node's box.
double node_lower_bound(const QueryView& v, const BvhNode& n, const double* p);
double node_lower_bound2(const QueryView& v, const BvhNode& n, const double* p);  // its square

// The nearest triangle of s within max_distance of p (shadow space). False when none.
bool surface_closest(const Surface& s, const SurfaceIndex& idx, const QueryView& v, const double* p,
                     double max_distance, IndexHit* out);
bool curve_closest(const Curve& c, const CurveIndex& idx, const QueryView& v, const double* p, double max_distance,
                   IndexHit* out);
// Every element within radius: calls keep(hit) for each (keep is a plain callback so
// nothing allocates). Returns how many were found.
using HitSink = void (*)(void* ctx, const IndexHit& hit);
// shadow: view_shadow(s, idx, v) for this very view, or null (the 4D boxes, projecting
// as it goes). The answer is the same either way.
uint32_t surface_within(const Surface& s, const SurfaceIndex& idx, const QueryView& v, const double* p, double radius,
                        HitSink sink, void* ctx, const ViewShadow* shadow = nullptr);
uint32_t curve_within(const Curve& c, const CurveIndex& idx, const QueryView& v, const double* p, double radius,
                      HitSink sink, void* ctx);
// The same, leaving out every element whose hit has its w inside [w_lo, w_hi] (the sheet
// the probe is on, when the window is its depth +- a gap) and stopping after `limit`
// hits: subtrees whose whole w range lies inside the window are never visited, so the
// search for another sheet costs about what finding it does, not the own sheet's size.
uint32_t surface_within_outside_depth(const Surface& s, const SurfaceIndex& idx, const QueryView& v, const double* p,
                                      double radius, double w_lo, double w_hi, uint32_t limit, HitSink sink, void* ctx,
                                      const ViewShadow* shadow = nullptr);
uint32_t curve_within_outside_depth(const Curve& c, const CurveIndex& idx, const QueryView& v, const double* p,
                                    double radius, double w_lo, double w_hi, uint32_t limit, HitSink sink, void* ctx);

// Hit for one triangle / segment (also used by modes' local walks).
IndexHit triangle_hit(const Surface& s, uint32_t f, const QueryView& v, const double* p);
IndexHit segment_hit(const Curve& c, uint32_t seg, const QueryView& v, const double* p);

}  // namespace sb::core
