// The broken surface diagram and its invariants; see surface_diagram.h.
//
// Index:
//   [SECTION] Mesh tables: edges, orientation, folds
//   [SECTION] Double curves: depth order, cut points, chords
//   [SECTION] Sheets: regions of each triangle between its chords
//   [SECTION] Relations, Fox colourings, Alexander polynomial
//   [SECTION] Triple points
//   [SECTION] Entry points
#include "surface_diagram.h"
#include "union_find.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <set>
#include <tuple>
#include <unordered_map>

namespace sb::core {
namespace {

using glm::dvec3;

// [SECTION] Mesh tables: edges, orientation, folds

struct Mesh {
  const Surface* s = nullptr;
  std::vector<dvec3> p;  // shadow positions
  std::vector<uint64_t> edge_keys;                     // sorted: (lo << 32 | hi) per edge
  std::vector<std::array<uint32_t, 2>> edge_verts;     // (lo, hi)
  std::vector<uint32_t> edge_first, edge_tri;          // the triangles on edge e: edge_tri[edge_first[e]..[e+1])
  std::vector<std::array<uint32_t, 3>> tri_edges;      // edge of (t[i], t[i+1])
  std::vector<int> orientation;                        // +1/-1 per triangle
  bool orientable = true;
  bool valid = true;  // every index in range
};

uint64_t edge_key(uint32_t a, uint32_t b) { return a < b ? (uint64_t(a) << 32 | b) : (uint64_t(b) << 32 | a); }

struct TrisOf {
  const uint32_t *b, *e;
  const uint32_t* begin() const { return b; }
  const uint32_t* end() const { return e; }
  size_t size() const { return size_t(e - b); }
};
TrisOf tris_of(const Mesh& m, uint32_t e) { return {m.edge_tri.data() + m.edge_first[e], m.edge_tri.data() + m.edge_first[e + 1]}; }
// The edge (a, b), or UINT32_MAX.
uint32_t find_edge(const Mesh& m, uint32_t a, uint32_t b) {
  const uint64_t k = edge_key(a, b);
  const auto it = std::lower_bound(m.edge_keys.begin(), m.edge_keys.end(), k);
  return it != m.edge_keys.end() && *it == k ? uint32_t(it - m.edge_keys.begin()) : UINT32_MAX;
}

Mesh mesh_tables(const Surface& s, const View4& view) {
  Mesh m;
  m.s = &s;
  const size_t nv = s.positions.size();
  m.p.resize(nv);
  for (size_t i = 0; i < nv; ++i) m.p[i] = project(view, s.positions[i]).position;
  m.tri_edges.resize(s.triangles.size());
  std::vector<std::pair<uint64_t, uint32_t>> sides;  // (edge key, triangle * 3 + i)
  sides.reserve(3 * s.triangles.size());
  for (uint32_t t = 0; t < s.triangles.size(); ++t) {
    const glm::u32vec3& tr = s.triangles[t];
    if (!(tr.x < nv && tr.y < nv && tr.z < nv)) {
      m.valid = false;
      continue;
    }
    for (uint32_t i = 0; i < 3; ++i) sides.push_back({edge_key(tr[i], tr[(i + 1) % 3]), 3 * t + i});
  }
  std::sort(sides.begin(), sides.end());
  for (size_t i = 0; i < sides.size(); ++i) {
    if (i == 0 || sides[i].first != sides[i - 1].first) {
      m.edge_keys.push_back(sides[i].first);
      m.edge_verts.push_back({uint32_t(sides[i].first >> 32), uint32_t(sides[i].first)});
      m.edge_first.push_back(uint32_t(i));
    }
    m.edge_tri.push_back(sides[i].second / 3);
    m.tri_edges[sides[i].second / 3][sides[i].second % 3] = uint32_t(m.edge_keys.size() - 1);
  }
  m.edge_first.push_back(uint32_t(sides.size()));
  // Orientation: neighbours across an edge run it in opposite directions.
  m.orientation.assign(s.triangles.size(), 0);
  auto runs_forward = [&](uint32_t t, uint32_t a, uint32_t b) {
    const glm::u32vec3& tr = s.triangles[t];
    for (int i = 0; i < 3; ++i)
      if (tr[i] == a && tr[(i + 1) % 3] == b) return true;
    return false;
  };
  std::vector<uint32_t> stack;
  for (uint32_t seed = 0; seed < s.triangles.size() && m.valid; ++seed) {
    if (m.orientation[seed]) continue;
    m.orientation[seed] = 1;
    stack.push_back(seed);
    while (!stack.empty()) {
      const uint32_t t = stack.back();
      stack.pop_back();
      for (int i = 0; i < 3; ++i) {
        const uint32_t e = m.tri_edges[t][i];
        const uint32_t a = s.triangles[t][i], b = s.triangles[t][(i + 1) % 3];
        if (tris_of(m, e).size() != 2) continue;
        for (uint32_t u : tris_of(m, e)) {
          if (u == t) continue;
          // u runs a->b too: u must be flipped relative to t.
          const int want = runs_forward(u, a, b) ? -m.orientation[t] : m.orientation[t];
          if (!m.orientation[u]) {
            m.orientation[u] = want;
            stack.push_back(u);
          } else if (m.orientation[u] != want) {
            m.orientable = false;
          }
        }
      }
    }
  }
  return m;
}

// A run of this many fold edges, this long (a fraction of the shadow's diagonal), is a fold
// curve, not the star of a branch point (a few edges) nor a fan of long thin triangles.
constexpr size_t FOLD_EDGES = 12;
constexpr double FOLD_EXTENT = 0.1;

// Edges along which the shadow folds back: the two triangles on the edge lie on the same
// side of it, less than 60 degrees apart. A branch point folds a few edges of its star; a
// fold curve (a view along the surface's tangent planes all along a curve) folds a chain.
void find_folds(const Mesh& m, SurfaceDiagram* d) {
  const Surface& s = *m.s;
  UnionFind uf(s.positions.size());
  std::vector<char> folded(m.edge_verts.size(), 0);
  for (uint32_t e = 0; e < m.edge_verts.size(); ++e) {
    if (tris_of(m, e).size() != 2) continue;
    const uint32_t u = m.edge_verts[e][0], v = m.edge_verts[e][1];
    auto apex = [&](uint32_t t) {
      const glm::u32vec3& tr = s.triangles[t];
      for (int i = 0; i < 3; ++i)
        if (tr[i] != u && tr[i] != v) return tr[i];
      return u;
    };
    const dvec3 pu = m.p[u], ev = m.p[v] - pu;
    const double ee = glm::dot(ev, ev);
    if (!(ee > 0)) continue;
    auto perp = [&](uint32_t a) {
      const dvec3 r = m.p[a] - pu;
      return r - (glm::dot(r, ev) / ee) * ev;
    };
    const dvec3 ra = perp(apex(tris_of(m, e).b[0])), rb = perp(apex(tris_of(m, e).b[1]));
    const double la = glm::length(ra), lb = glm::length(rb);
    if (!(la > 0 && lb > 0)) continue;
    if (glm::dot(ra, rb) > 0.5 * la * lb) {
      folded[e] = 1;
      ++d->fold_edges;
      uf.unite(u, v);
    }
  }
  // Each connected run of fold edges: its edge count and the extent of its vertices.
  struct Run {
    size_t edges = 0;
    dvec3 lo{HUGE_VAL}, hi{-HUGE_VAL};
  };
  std::unordered_map<uint32_t, Run> runs;
  dvec3 lo(HUGE_VAL), hi(-HUGE_VAL);
  for (const dvec3& p : m.p) lo = glm::min(lo, p), hi = glm::max(hi, p);
  for (uint32_t e = 0; e < m.edge_verts.size(); ++e) {
    if (!folded[e]) continue;
    Run& r = runs[uf.find(m.edge_verts[e][0])];
    ++r.edges;
    for (uint32_t v : m.edge_verts[e]) r.lo = glm::min(r.lo, m.p[v]), r.hi = glm::max(r.hi, m.p[v]);
  }
  const double diag = glm::length(hi - lo);
  for (const auto& [root, r] : runs) {
    const double extent = diag > 0 ? glm::length(r.hi - r.lo) / diag : 0;
    if (r.edges >= FOLD_EDGES && extent > d->fold_extent) d->fold_extent = extent;
    d->longest_fold = std::max(d->longest_fold, r.edges);
  }
}

// [SECTION] Double curves: depth order, cut points, chords

// Where the farther sheet of a double curve crosses a mesh edge: the sheet is cut there.
struct Cut {
  uint32_t edge = 0;
  double along = 0;     // parameter along the edge (lo to hi)
  uint32_t index = 0;   // position among the edge's cuts, lo to hi
};

// A run of consecutive segments of one curve under one triangle: the farther sheet's cut
// through that triangle, from cut `from` to cut `to` (or a loose end, -1: a slit ending at
// a branch point, which does not separate).
struct Chord {
  uint32_t tri = 0, curve = 0;
  std::vector<uint32_t> segs;    // segment indices, in order
  std::vector<dvec3> points;     // the polyline, from its start to its end
  int64_t from = -1, to = -1;    // cut ids
  bool separating() const { return from >= 0 && to >= 0; }
};

struct CurveLabels {
  std::vector<uint32_t> over, under;  // per segment
  std::vector<int64_t> cut_at;        // per point: cut id, or -1
  std::vector<uint32_t> chord_of;     // per segment
};

size_t segment_count(const ShadowCurve& c) { return c.near_face.size(); }
uint32_t seg_end_point(const ShadowCurve& c, size_t k) { return uint32_t((k + 1) % c.points.size()); }

// [SECTION] Sheets: regions of each triangle between its chords

// A triangle cut by its separating chords, as a planar arrangement: the chords split at
// their crossings (triple points of the diagram) into pieces, the boundary into arcs
// between consecutive cuts; the faces of this graph are the triangle's regions. Faces,
// not sides of each chord: two chords that cross twice (coarse meshes near triple points)
// leave two regions on the same sides of both.
struct TriangleRegions {
  int axis = 2;                            // the dropped coordinate (drop_axis)
  bool mirrored = false;                   // x negated so that the vertex order runs counterclockwise
  std::vector<uint32_t> chords;            // separating chords in this triangle
  std::vector<std::vector<double>> splits;  // per chord: where its pieces end (segment index + t), sorted
  std::vector<std::vector<uint32_t>> left, right;  // per chord, per piece: the faces on each side
  std::vector<uint32_t> arc_face;          // per boundary arc: its face
  std::array<uint32_t, 3> vertex_arc{};    // per corner (in the triangle's order): the arc holding it
  std::vector<uint32_t> face_sheet;        // per face
};

struct Builder {
  Builder(const Mesh& mesh, const std::vector<ShadowCurve>& cs, SurfaceDiagram& diagram)
      : m(mesh), curves(cs), d(diagram) {}
  const Mesh& m;
  const std::vector<ShadowCurve>& curves;
  SurfaceDiagram& d;
  std::vector<CurveLabels> labels;
  std::vector<Cut> cuts;
  std::vector<std::vector<uint32_t>> edge_cuts;  // per edge: cut ids, lo to hi
  std::vector<uint32_t> edge_base;               // per edge: first interval node
  std::vector<Chord> chords;
  std::vector<std::vector<uint32_t>> tri_chords;  // all chords per triangle
  std::unordered_map<uint32_t, TriangleRegions> regions;  // triangles with separating chords
  std::vector<uint32_t> sheet_of_node;
  std::string problem;

  void fail(const std::string& why) {
    if (problem.empty()) problem = why;
  }

  // Which face of segment k is the near sheet, consistently along each curve.
  void depth_order() {
    labels.resize(curves.size());
    for (size_t ci = 0; ci < curves.size(); ++ci) {
      const ShadowCurve& c = curves[ci];
      const size_t ns = segment_count(c);
      CurveLabels& L = labels[ci];
      L.over.resize(ns);
      L.under.resize(ns);
      L.cut_at.assign(c.points.size(), -1);
      L.chord_of.assign(ns, 0);
      if (ns == 0) continue;
      if (c.point_events.size() != c.points.size()) {
        fail("a double curve without its events");
        continue;
      }
      // Follow one sheet along the curve: at the event between segments k-1 and k, the
      // event's triangle z is a face of both, on the same sheet.
      std::vector<uint32_t> s1(ns), s2(ns);
      s1[0] = c.near_face[0], s2[0] = c.far_face[0];
      long votes = 1;
      for (size_t k = 1; k < ns; ++k) {
        const uint32_t z = c.point_events[k].z;
        const uint32_t a = c.near_face[k], b = c.far_face[k];
        const uint32_t other = a == z ? b : a;
        if ((a != z && b != z) || (s1[k - 1] != z && s2[k - 1] != z)) {
          fail("a double curve whose segments do not share a sheet");
          s1[k] = a, s2[k] = b;
        } else if (s1[k - 1] == z) {
          s1[k] = z, s2[k] = other;
        } else {
          s2[k] = z, s1[k] = other;
        }
        votes += s1[k] == a ? 1 : -1;
      }
      bool flips = false;
      for (size_t k = 0; k < ns; ++k) flips |= (s1[k] == c.near_face[k]) != (votes >= 0);
      if (flips)
        fail("the sheets change depth order along a double curve (they meet in R^4): not a broken surface diagram");
      for (size_t k = 0; k < ns; ++k) {
        L.over[k] = votes >= 0 ? s1[k] : s2[k];
        L.under[k] = votes >= 0 ? s2[k] : s1[k];
      }
    }
  }

  // The events where the under sheet crosses a mesh edge (the event's triangle is the over one).
  void find_cuts() {
    edge_cuts.assign(m.edge_verts.size(), {});
    for (size_t ci = 0; ci < curves.size(); ++ci) {
      const ShadowCurve& c = curves[ci];
      const size_t ns = segment_count(c);
      if (ns == 0 || c.point_events.size() != c.points.size()) continue;
      for (size_t k = 0; k < c.points.size(); ++k) {
        // A segment at this point: k (leaving it) or, at an open curve's last point, k - 1.
        const size_t seg = k < ns ? k : ns - 1;
        const glm::u32vec3 ev = c.point_events[k];
        if (ev.z != labels[ci].over[seg]) continue;
        const uint32_t edge = find_edge(m, ev.x, ev.y);
        if (edge == UINT32_MAX) {
          fail("a double curve event on an edge the mesh does not have");
          continue;
        }
        Cut cut;
        cut.edge = edge;
        const dvec3 a = m.p[ev.x], b = m.p[ev.y];
        const double len2 = glm::dot(b - a, b - a);
        cut.along = len2 > 0 ? glm::dot(c.points[k] - a, b - a) / len2 : 0;
        labels[ci].cut_at[k] = int64_t(cuts.size());
        edge_cuts[cut.edge].push_back(uint32_t(cuts.size()));
        cuts.push_back(cut);
      }
    }
    uint32_t nodes = 0;
    edge_base.resize(m.edge_verts.size());
    for (uint32_t e = 0; e < edge_cuts.size(); ++e) {
      std::sort(edge_cuts[e].begin(), edge_cuts[e].end(), [&](uint32_t x, uint32_t y) {
        return cuts[x].along < cuts[y].along || (cuts[x].along == cuts[y].along && x < y);
      });
      for (uint32_t i = 0; i < edge_cuts[e].size(); ++i) cuts[edge_cuts[e][i]].index = i;
      edge_base[e] = nodes;
      nodes += uint32_t(edge_cuts[e].size() + 1);
    }
    sheet_of_node.assign(nodes, 0);
  }

  // The runs of segments under one triangle.
  void find_chords() {
    tri_chords.assign(m.s->triangles.size(), {});
    for (size_t ci = 0; ci < curves.size(); ++ci) {
      const ShadowCurve& c = curves[ci];
      const size_t ns = segment_count(c);
      CurveLabels& L = labels[ci];
      if (ns == 0) continue;
      size_t start = 0;
      if (c.closed) {
        while (start < ns && L.under[start] == L.under[(start + ns - 1) % ns]) ++start;
        if (start == ns) {
          fail("a double curve lies within one triangle (the mesh is too coarse for this view)");
          continue;
        }
      }
      Chord* cur = nullptr;
      for (size_t step = 0; step < ns; ++step) {
        const size_t k = (start + step) % ns;
        if (!cur || L.under[k] != cur->tri) {
          if (cur) cur->to = L.cut_at[k];
          chords.emplace_back();
          cur = &chords.back();
          cur->tri = L.under[k];
          cur->curve = uint32_t(ci);
          cur->from = L.cut_at[k];
          cur->points.push_back(c.points[k]);
        }
        cur->segs.push_back(uint32_t(k));
        cur->points.push_back(c.points[seg_end_point(c, k)]);
        L.chord_of[k] = uint32_t(chords.size() - 1);
      }
      if (cur) cur->to = L.cut_at[c.closed ? start : c.points.size() - 1];
    }
    for (uint32_t i = 0; i < chords.size(); ++i) {
      tri_chords[chords[i].tri].push_back(i);
      // A cut must lie on an edge of the chord's triangle.
      for (int64_t cut : {chords[i].from, chords[i].to}) {
        if (cut < 0) continue;
        const auto& te = m.tri_edges[chords[i].tri];
        if (te[0] != cuts[cut].edge && te[1] != cuts[cut].edge && te[2] != cuts[cut].edge)
          fail("a cut of a double curve off its triangle's edges");
      }
    }
  }

  // The edge intervals of triangle t in the triangle's own cyclic order, each with the cut
  // that follows it (-1 at the edge's end).
  void boundary(uint32_t t, std::vector<std::pair<uint32_t, int64_t>>* out) const {
    out->clear();
    const glm::u32vec3& tr = m.s->triangles[t];
    for (int i = 0; i < 3; ++i) {
      const uint32_t e = m.tri_edges[t][i];
      const bool forward = tr[i] < tr[(i + 1) % 3];
      const auto& ec = edge_cuts[e];
      const size_t n = ec.size();
      for (size_t j = 0; j <= n; ++j) {
        const size_t interval = forward ? j : n - j;
        const int64_t next = j < n ? int64_t(ec[forward ? j : n - 1 - j]) : -1;
        out->push_back({edge_base[e] + uint32_t(interval), next});
      }
    }
  }

  void build_sheets() {
    UnionFind uf(sheet_of_node.size());
    std::vector<std::pair<uint32_t, int64_t>> bd;
    std::vector<uint32_t> sep;
    std::vector<std::vector<uint32_t>> inner;  // per region triangle: its faces that touch no edge
    std::vector<uint32_t> inner_tris;
    for (uint32_t t = 0; t < m.s->triangles.size(); ++t) {
      if (!m.valid) break;
      if (tri_chords[t].empty()) {  // uncut: its nine or so intervals are one region
        for (uint32_t e : m.tri_edges[t])
          for (uint32_t j = 0; j <= edge_cuts[e].size(); ++j) uf.unite(edge_base[m.tri_edges[t][0]], edge_base[e] + j);
        continue;
      }
      boundary(t, &bd);
      sep.clear();
      for (uint32_t ch : tri_chords[t])
        if (chords[ch].separating()) sep.push_back(ch);
      // A slit (one end at a branch point) crossed by a chord that separates does cut the
      // triangle between the crossing and its edge: it joins the arrangement as a
      // dangling edge.
      if (!sep.empty())
        for (uint32_t ch : tri_chords[t])
          if (!chords[ch].separating() && (chords[ch].from >= 0 || chords[ch].to >= 0)) sep.push_back(ch);
      if (sep.empty()) {
        for (const auto& [node, cut] : bd) uf.unite(bd[0].first, node);
        continue;
      }
      // Cyclic positions of the cuts; arc p runs from the cut at position p to the next.
      std::unordered_map<uint32_t, uint32_t> pos;
      for (const auto& [node, cut] : bd)
        if (cut >= 0) pos.emplace(uint32_t(cut), uint32_t(pos.size()));
      const uint32_t M = uint32_t(pos.size());
      std::vector<uint32_t> arc_of_interval(bd.size());
      uint32_t arc = M - 1;
      for (size_t i = 0; i < bd.size(); ++i) {
        arc_of_interval[i] = arc;
        if (bd[i].second >= 0) arc = pos.at(uint32_t(bd[i].second));
      }
      TriangleRegions& R = regions[t];
      R.chords = sep;
      // bd lists each edge's intervals from the corner it starts at (boundary()).
      for (size_t i = 0, corner = 0; corner < 3; i += edge_cuts[m.tri_edges[t][corner]].size() + 1, ++corner)
        R.vertex_arc[corner] = arc_of_interval[i];
      R.axis = drop_axis(t);
      {
        const glm::u32vec3& tr = m.s->triangles[t];
        R.mirrored = cross2(flat(m.p[tr.x], R.axis), flat(m.p[tr.y], R.axis), flat(m.p[tr.z], R.axis)) < 0;
      }
      const uint32_t nfaces = arrange(R, M, pos);
      if (nfaces == 0) continue;  // fail() said why
      // Intervals of one arc lie in one face; the arcs of one face are one region.
      std::vector<int64_t> face_node(nfaces, -1);
      for (size_t i = 0; i < bd.size(); ++i) {
        int64_t& n = face_node[R.arc_face[arc_of_interval[i]]];
        if (n < 0) n = bd[i].first;
        else uf.unite(uint32_t(n), bd[i].first);
      }
      R.face_sheet.assign(nfaces, UINT32_MAX);
      inner.emplace_back();
      inner_tris.push_back(t);
      for (uint32_t f = 0; f < nfaces; ++f) {
        if (face_node[f] >= 0) R.face_sheet[f] = uint32_t(face_node[f]);  // a node for now
        else inner.back().push_back(f);
      }
    }
    std::vector<uint32_t> id(sheet_of_node.size(), UINT32_MAX);
    uint32_t count = 0;
    for (uint32_t n = 0; n < sheet_of_node.size(); ++n) {
      uint32_t& r = id[uf.find(n)];
      if (r == UINT32_MAX) r = count++;
      sheet_of_node[n] = r;
    }
    for (auto& [t, R] : regions)
      for (uint32_t& f : R.face_sheet)
        if (f != UINT32_MAX) f = sheet_of_node[f];
    // A face that touches none of the triangle's edges (two chords crossing twice make a
    // lens): a sheet of its own, numbered in triangle order.
    for (size_t i = 0; i < inner_tris.size(); ++i)
      for (uint32_t f : inner[i]) regions[inner_tris[i]].face_sheet[f] = count++;
    d.sheets = count;
  }

  // The faces of R's arrangement (M cuts on the boundary); R.left/right/arc_face filled.
  // Returns the number of faces, 0 (with fail) when the walk does not close.
  uint32_t arrange(TriangleRegions& R, uint32_t M, const std::unordered_map<uint32_t, uint32_t>& pos) {
    const size_t nc = R.chords.size();
    auto pt = [&](const dvec3& p) {
      glm::dvec2 q = flat(p, R.axis);
      if (R.mirrored) q.x = -q.x;
      return q;
    };
    std::vector<std::vector<glm::dvec2>> P(nc);
    for (size_t j = 0; j < nc; ++j)
      for (const dvec3& p : chords[R.chords[j]].points) P[j].push_back(pt(p));
    // Crossings between chord segments: vertices of the arrangement after the M cuts.
    struct Hit {
      double at;      // segment index + t along the chord
      uint32_t vertex;
      glm::dvec2 dir;  // the chord's direction there
    };
    std::vector<std::vector<Hit>> hits(nc);
    uint32_t nv = M;
    for (size_t i = 0; i < nc; ++i)
      for (size_t j = i; j < nc; ++j)
        for (size_t a = 0; a + 1 < P[i].size(); ++a)
          for (size_t b = i == j ? a + 2 : 0; b + 1 < P[j].size(); ++b) {
            const glm::dvec2 &p0 = P[i][a], &p1 = P[i][a + 1], &q0 = P[j][b], &q1 = P[j][b + 1];
            if (!crosses(p0, p1, q0, q1)) continue;
            const double den = cross2({0, 0}, p1 - p0, q1 - q0);
            const double ta = std::clamp(cross2({0, 0}, q0 - p0, q1 - q0) / den, 0.0, 1.0);
            const double tb = std::clamp(cross2({0, 0}, q0 - p0, p1 - p0) / den, 0.0, 1.0);
            hits[i].push_back({double(a) + ta, nv, p1 - p0});
            hits[j].push_back({double(b) + tb, nv, q1 - q0});
            ++nv;
          }
    // Half-edges: boundary arc a is half-edge a (counterclockwise, the inside on its left);
    // chord pieces follow, forward (2 h) and backward (2 h + 1) after M.
    struct He {
      uint32_t dest;
      glm::dvec2 dir;  // leaving its origin
    };
    std::vector<He> he(M);
    for (uint32_t a = 0; a < M; ++a) he[a] = {(a + 1) % M, {0, 0}};
    std::vector<uint32_t> chord_out(M, UINT32_MAX);          // per cut: the chord half-edge leaving it
    // A slit's loose end is a vertex of its own, where the walk turns back.
    std::vector<uint32_t> tip_from(nc, UINT32_MAX), tip_to(nc, UINT32_MAX);
    for (size_t j = 0; j < nc; ++j) {
      if (chords[R.chords[j]].from < 0) tip_from[j] = nv++;
      if (chords[R.chords[j]].to < 0) tip_to[j] = nv++;
    }
    std::vector<std::vector<uint32_t>> around(nv);           // per inner vertex: leaving half-edges
    std::vector<std::vector<uint32_t>> first_he(nc);         // per chord, per piece: its forward half-edge
    R.splits.assign(nc, {});
    for (size_t j = 0; j < nc; ++j) {
      std::sort(hits[j].begin(), hits[j].end(), [](const Hit& x, const Hit& y) { return x.at < y.at; });
      const Chord& c = chords[R.chords[j]];
      const uint32_t start = c.from >= 0 ? pos.at(uint32_t(c.from)) : tip_from[j];
      const uint32_t end = c.to >= 0 ? pos.at(uint32_t(c.to)) : tip_to[j];
      std::vector<uint32_t> vs{start};
      for (const Hit& h : hits[j]) vs.push_back(h.vertex), R.splits[j].push_back(h.at);
      vs.push_back(end);
      for (size_t k = 0; k + 1 < vs.size(); ++k) {
        const uint32_t f = uint32_t(he.size());
        const glm::dvec2 d_out = k == 0 ? P[j][1] - P[j][0] : hits[j][k - 1].dir;
        const glm::dvec2 d_in = k + 2 == vs.size() ? P[j].back() - P[j][P[j].size() - 2] : hits[j][k].dir;
        he.push_back({vs[k + 1], d_out});
        he.push_back({vs[k], -d_in});
        first_he[j].push_back(f);
        if (k == 0 && start < M) chord_out[start] = f;
        else around[vs[k]].push_back(f);
        if (k + 2 == vs.size() && end < M) chord_out[end] = f + 1;
        else around[vs[k + 1]].push_back(f + 1);
      }
    }
    for (uint32_t v = M; v < nv; ++v) {
      if (around[v].size() != 4 && around[v].size() != 1) {
        fail("a triple point of the double curves the diagram cannot resolve");
        return 0;
      }
      std::sort(around[v].begin(), around[v].end(), [&](uint32_t x, uint32_t y) {
        return std::atan2(he[x].dir.y, he[x].dir.x) < std::atan2(he[y].dir.y, he[y].dir.x);
      });
    }
    auto twin = [&](uint32_t h) { return h ^ 1u; };  // chord half-edges only (M offset is even below)
    const uint32_t base = M;
    auto twin_of = [&](uint32_t h) { return base + twin(h - base); };
    // The next half-edge round the face on h's left: at a cut, from the chord onto the
    // boundary and from the boundary onto the chord (or on along the boundary at the end
    // of a slit, which separates nothing); at a crossing, the one just clockwise of h's twin.
    auto next = [&](uint32_t h) -> uint32_t {
      const uint32_t v = he[h].dest;
      if (v < M) return h < M && chord_out[v] != UINT32_MAX ? chord_out[v] : v;
      const uint32_t tw = twin_of(h);
      const auto& r = around[v];
      const size_t i = size_t(std::find(r.begin(), r.end(), tw) - r.begin());
      return r[(i + r.size() - 1) % r.size()];
    };
    std::vector<uint32_t> face(he.size(), UINT32_MAX);
    uint32_t nfaces = 0;
    for (uint32_t h0 = 0; h0 < he.size(); ++h0) {
      if (face[h0] != UINT32_MAX) continue;
      uint32_t h = h0;
      for (size_t steps = 0; face[h] == UINT32_MAX; ++steps) {
        if (steps > he.size()) {
          fail("a triangle's regions do not close (the double curves cross in a way the diagram cannot resolve)");
          return 0;
        }
        face[h] = nfaces;
        h = next(h);
      }
      if (h != h0) {
        fail("a triangle's regions do not close (the double curves cross in a way the diagram cannot resolve)");
        return 0;
      }
      ++nfaces;
    }
    R.arc_face.assign(face.begin(), face.begin() + M);
    R.left.assign(nc, {});
    R.right.assign(nc, {});
    for (size_t j = 0; j < nc; ++j)
      for (uint32_t f : first_he[j]) {
        R.left[j].push_back(face[f]);
        R.right[j].push_back(face[f + 1]);
      }
    return nfaces;
  }

  // 2D coordinates in triangle t's plane (its dominant normal axis dropped).
  int drop_axis(uint32_t t) const {
    const glm::u32vec3& tr = m.s->triangles[t];
    const dvec3 n = glm::abs(glm::cross(m.p[tr.y] - m.p[tr.x], m.p[tr.z] - m.p[tr.x]));
    return n.x >= n.y && n.x >= n.z ? 0 : (n.y >= n.z ? 1 : 2);
  }
  static glm::dvec2 flat(const dvec3& p, int axis) {
    return axis == 0 ? glm::dvec2(p.y, p.z) : axis == 1 ? glm::dvec2(p.z, p.x) : glm::dvec2(p.x, p.y);
  }
  static double cross2(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c) {
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  }
  static bool crosses(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c, const glm::dvec2& e) {
    const double d1 = cross2(a, b, c), d2 = cross2(a, b, e), d3 = cross2(c, e, a), d4 = cross2(c, e, b);
    return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
  }

  // The sheet of the region of triangle t holding x (not on a chord): the face beside
  // the first chord piece met on the way from x to a corner of the triangle, or the face
  // of that corner's boundary arc when none is met. Of the three corners, the one whose way
  // passes farthest from every chord vertex (a way through a polyline's joint would test
  // both segments there inexactly).
  uint32_t sheet_at(uint32_t t, const dvec3& x) const {
    const auto it = regions.find(t);
    if (it == regions.end()) return sheet_of_node[edge_base[m.tri_edges[t][0]]];
    const TriangleRegions& R = it->second;
    auto pt = [&](const dvec3& p) {
      glm::dvec2 q = flat(p, R.axis);
      if (R.mirrored) q.x = -q.x;
      return q;
    };
    const glm::dvec2 X = pt(x);
    const glm::u32vec3& tr = m.s->triangles[t];
    int corner = 0;
    double clearance = -1;
    for (int c = 0; c < 3; ++c) {
      const glm::dvec2 V = pt(m.p[tr[c]]), d = V - X;
      const double len = glm::length(d);
      double worst = HUGE_VAL;
      for (uint32_t ch : R.chords)
        for (const dvec3& p : chords[ch].points) {
          const glm::dvec2 q = pt(p) - X;
          const double along = glm::dot(q, d);
          if (along < 0 || along > len * len || !(len > 0)) continue;
          worst = std::min(worst, std::abs(q.x * d.y - q.y * d.x) / len);
        }
      if (worst > clearance) clearance = worst, corner = c;
    }
    const glm::dvec2 V = pt(m.p[tr[corner]]);
    double best = HUGE_VAL;
    uint32_t face = R.arc_face[R.vertex_arc[corner]];
    for (size_t j = 0; j < R.chords.size(); ++j) {
      const auto& pts = chords[R.chords[j]].points;
      for (size_t a = 0; a + 1 < pts.size(); ++a) {
        const glm::dvec2 p0 = pt(pts[a]), p1 = pt(pts[a + 1]);
        if (!crosses(X, V, p0, p1)) continue;
        const double den = cross2({0, 0}, V - X, p1 - p0);
        const double s = cross2({0, 0}, p0 - X, p1 - p0) / den;  // along x -> vertex
        if (s >= best) continue;
        best = s;
        const double u = std::clamp(cross2({0, 0}, p0 - X, V - X) / den, 0.0, 1.0);
        const uint32_t piece = piece_at(R, j, double(a) + u);
        face = cross2(p0, p1, X) > 0 ? R.left[j][piece] : R.right[j][piece];
      }
    }
    return R.face_sheet[face];
  }

  static uint32_t piece_at(const TriangleRegions& R, size_t j, double at) {
    const auto& s = R.splits[j];
    return uint32_t(std::upper_bound(s.begin(), s.end(), at) - s.begin());
  }

  // The sheets on the left and right of chord `chord` of triangle t at `at` (segment index
  // within the chord + t); false when the chord does not separate t.
  bool sides_at(uint32_t t, uint32_t chord, double at, uint32_t* left, uint32_t* right) const {
    const auto it = regions.find(t);
    if (it == regions.end()) return false;
    const TriangleRegions& R = it->second;
    const auto f = std::find(R.chords.begin(), R.chords.end(), chord);
    if (f == R.chords.end()) return false;
    const size_t j = size_t(f - R.chords.begin());
    const uint32_t piece = piece_at(R, j, at);
    *left = R.face_sheet[R.left[j][piece]];
    *right = R.face_sheet[R.right[j][piece]];
    return true;
  }

  // Where segment p0 p1 (in triangle t's plane) crosses t's separating chords: t in (0, 1).
  void crossings_along(uint32_t t, const dvec3& p0, const dvec3& p1, std::vector<double>* out) const {
    const auto it = regions.find(t);
    if (it == regions.end()) return;
    const TriangleRegions& R = it->second;
    const glm::dvec2 a = flat(p0, R.axis), b = flat(p1, R.axis);
    for (uint32_t ch : R.chords) {
      const auto& pts = chords[ch].points;
      for (size_t k = 0; k + 1 < pts.size(); ++k) {
        const glm::dvec2 q0 = flat(pts[k], R.axis), q1 = flat(pts[k + 1], R.axis);
        if (!crosses(a, b, q0, q1)) continue;
        const double den = cross2({0, 0}, b - a, q1 - q0);
        out->push_back(std::clamp(cross2({0, 0}, q0 - a, q1 - q0) / den, 0.0, 1.0));
      }
    }
  }
};

// [SECTION] Relations, Fox colourings, Alexander polynomial

// The Wirtinger relations of the diagram, one per double-curve piece, as the colourings
// (fox_colourings.h) and the Alexander matrix read them.
using Relation = FoxRelation;

// Polynomials over F_p, p = 2^31 - 1, coefficients low to high, no trailing zeros.
constexpr uint64_t P = 2147483647ull;
using Poly = std::vector<uint64_t>;

void trim(Poly& a) {
  while (!a.empty() && a.back() == 0) a.pop_back();
}
uint64_t pw(uint64_t b, uint64_t e) {
  uint64_t r = 1;
  for (b %= P; e; e >>= 1, b = b * b % P)
    if (e & 1) r = r * b % P;
  return r;
}
// a -= q b, q = c t^s.
void sub_scaled(Poly& a, const Poly& b, uint64_t c, size_t s) {
  if (a.size() < b.size() + s) a.resize(b.size() + s, 0);
  for (size_t i = 0; i < b.size(); ++i) a[i + s] = (a[i + s] + P - b[i] * c % P) % P;
  trim(a);
}
Poly mul(const Poly& a, const Poly& b) {
  if (a.empty() || b.empty()) return {};
  Poly r(a.size() + b.size() - 1, 0);
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j) r[i + j] = (r[i + j] + a[i] * b[j]) % P;
  trim(r);
  return r;
}

// The gcd of the maximal minors of the matrix (rows of polynomials, `cols` columns) over
// F_p[t], a principal ideal domain: unimodular row operations keep the ideal of maximal
// minors, and after a Euclidean elimination to echelon form it is the pivots' product.
Poly maximal_minor_gcd(std::vector<std::vector<Poly>> rows, size_t cols) {
  Poly det{1};
  size_t r0 = 0;
  for (size_t c = 0; c < cols; ++c) {
    for (;;) {
      // The row with the lowest-degree nonzero entry in column c becomes the pivot.
      size_t best = SIZE_MAX;
      for (size_t r = r0; r < rows.size(); ++r)
        if (!rows[r][c].empty() && (best == SIZE_MAX || rows[r][c].size() < rows[best][c].size())) best = r;
      if (best == SIZE_MAX) return {};  // rank below cols: every maximal minor vanishes
      std::swap(rows[best], rows[r0]);
      const Poly& piv = rows[r0][c];
      const uint64_t lead_inv = pw(piv.back(), P - 2);
      bool done = true;
      for (size_t r = r0 + 1; r < rows.size(); ++r) {
        while (!rows[r][c].empty() && rows[r][c].size() >= piv.size()) {
          const uint64_t q = rows[r][c].back() * lead_inv % P;
          const size_t s = rows[r][c].size() - piv.size();
          for (size_t k = c; k < cols; ++k)
            if (!rows[r0][k].empty()) sub_scaled(rows[r][k], rows[r0][k], q, s);
        }
        if (!rows[r][c].empty()) done = false;
      }
      if (done) break;
    }
    det = mul(det, rows[r0][c]);
    ++r0;
  }
  return det;
}

// Delta from the relations: Fox derivatives of x_over x_back x_over^-1 x_front^-1 with
// every generator sent to t: (1 - t) at over, t at back, -1 at front. One column deleted
// (the columns sum to zero, so any one will do).
std::optional<knots::Polynomial> alexander(const std::vector<Relation>& all, size_t all_sheets, std::string* problem) {
  if (all_sheets == 0) return std::nullopt;
  std::vector<Relation> rels = all;
  size_t sheets = 0;
  merge_trivial_relations(&rels, all_sheets, false, &sheets);
  const size_t cols = sheets - 1;
  std::vector<std::vector<Poly>> rows;
  for (const Relation& r : rels) {
    std::vector<Poly> row(cols);
    auto add = [&](uint32_t sheet, const Poly& v) {
      if (sheet == 0) return;
      Poly& e = row[sheet - 1];
      if (e.size() < v.size()) e.resize(v.size(), 0);
      for (size_t i = 0; i < v.size(); ++i) e[i] = (e[i] + v[i]) % P;
      trim(e);
    };
    add(r.over, {1, P - 1});
    add(r.back, {0, 1});
    add(r.front, {P - 1});
    if (std::any_of(row.begin(), row.end(), [](const Poly& e) { return !e.empty(); })) rows.push_back(std::move(row));
  }
  Poly g = cols == 0 ? Poly{1} : maximal_minor_gcd(std::move(rows), cols);
  knots::Polynomial out;
  if (g.empty()) {
    *problem = "the group read from this diagram is not a 2-knot's (Delta = 0): the mesh is too coarse for this view";
    return std::nullopt;
  }
  uint64_t at1 = 0;
  for (uint64_t c : g) at1 = (at1 + c) % P;
  if (at1 == 0) {
    *problem = "the group read from this diagram is not a 2-knot's (Delta(1) = 0): the mesh is too coarse for this view";
    return std::nullopt;
  }
  const uint64_t scale = pw(at1, P - 2);  // Delta(1) = 1 pins the unit down to a sign
  size_t low = 0;
  while (low < g.size() && g[low] == 0) ++low;
  for (size_t i = low; i < g.size(); ++i) {
    const uint64_t v = g[i] * scale % P;
    out.coeffs.push_back(v > P / 2 ? (long long)v - (long long)P : (long long)v);
  }
  if (!out.coeffs.empty() && out.coeffs.back() < 0)
    for (long long& v : out.coeffs) v = -v;
  return out;
}

// [SECTION] Triple points

// Two double curves crossing inside a triangle: three such crossings (one in each of the
// three sheets' triangles) make one triple point.
size_t triple_points(const Mesh& m, const std::vector<ShadowCurve>& curves) {
  struct Piece {
    dvec3 a, b;
    uint32_t partner;
  };
  std::unordered_map<uint32_t, std::vector<Piece>> on;
  for (const ShadowCurve& c : curves)
    for (size_t k = 0; k < segment_count(c); ++k) {
      const dvec3 a = c.points[k], b = c.points[seg_end_point(c, k)];
      on[c.near_face[k]].push_back({a, b, c.far_face[k]});
      on[c.far_face[k]].push_back({a, b, c.near_face[k]});
    }
  size_t crossings = 0;
  for (const auto& [t, pieces] : on) {
    if (pieces.size() < 2) continue;
    const glm::u32vec3& tr = m.s->triangles[t];
    const dvec3 n = glm::abs(glm::cross(m.p[tr.y] - m.p[tr.x], m.p[tr.z] - m.p[tr.x]));
    const int axis = n.x >= n.y && n.x >= n.z ? 0 : (n.y >= n.z ? 1 : 2);
    for (size_t i = 0; i < pieces.size(); ++i)
      for (size_t j = i + 1; j < pieces.size(); ++j)
        if (Builder::crosses(Builder::flat(pieces[i].a, axis), Builder::flat(pieces[i].b, axis),
                             Builder::flat(pieces[j].a, axis), Builder::flat(pieces[j].b, axis)))
          ++crossings;
  }
  return (crossings + 1) / 3;
}

std::string plural(size_t n, const std::string& one, const std::string& many) {
  return std::to_string(n) + " " + (n == 1 ? one : many);
}

}  // namespace

// [SECTION] Entry points

// Pieces of a segment shorter than this fraction of it are floating-point slivers.
constexpr double SPLIT_EPS = 1e-7;

SurfaceDiagram surface_diagram(const Surface& s, const View4& view, const ShadowDoubleCurves& dc) {
  SurfaceDiagram d;
  const Mesh m = mesh_tables(s, view);
  const std::vector<ShadowCurve>& curves = dc.curves;
  d.coincident_pairs = dc.coincident_pairs;
  for (const ShadowCurve& c : curves) {
    if (segment_count(c) == 0) continue;
    if (c.closed) {
      ++d.closed_curves;
      continue;
    }
    ++d.arcs;
    for (size_t end : {size_t(0), c.points.size() - 1}) {
      const glm::u32vec3 ev = end < c.point_events.size() ? c.point_events[end] : glm::u32vec3(0);
      const uint32_t edge = find_edge(m, ev.x, ev.y);
      const bool boundary = edge != UINT32_MAX && tris_of(m, edge).size() < 2;
      ++(boundary ? d.boundary_ends : d.branch_points);
    }
  }
  if (!m.valid) {
    d.problem = "the mesh names vertices it does not have";
    return d;
  }
  // Perspective: a vertex at or behind the 4D eye is sent through infinity, so the
  // projected mesh is no shadow of the surface (its folds and overlaps would be blamed).
  for (const glm::dvec4& p : s.positions)
    if (reaches_eye(view, p)) {
      char why[160];
      std::snprintf(why, sizeof why, "a vertex at w = %.3g, the eye at w = %.3g", (view.rotation * p).w, view.eye_distance);
      d.problem = "not a generic view: the surface reaches the 4D eye (" + std::string(why) +
                  "), so its perspective shadow is not a map of it; move the eye farther out";
      return d;
    }
  find_folds(m, &d);
  d.triple_points = triple_points(m, curves);
  if (d.coincident_pairs > 0)
    d.problem = "not a generic view: the shadow covers a region twice (" +
                plural(d.coincident_pairs, "pair", "pairs") + " of triangles on one plane)";
  else if (d.fold_extent >= FOLD_EXTENT)
    d.problem = "not a generic view: the shadow folds back along a curve (" + std::to_string(d.longest_fold) +
                " mesh edges in a row), the view direction tangent to the surface all along it";
  d.generic = d.problem.empty();
  if (!d.generic) return d;

  Builder b(m, curves, d);
  b.depth_order();
  b.find_cuts();
  b.find_chords();
  b.build_sheets();
  std::vector<Relation> rels;
  std::vector<double> splits;
  // Per chord: the over sheets' normals against the under sheet's left, summed along it
  // (weighted by length, so a short step back is outvoted by the chord it lies in).
  std::vector<double> chord_side(b.chords.size(), 0.0);
  for (size_t ci = 0; ci < curves.size() && b.problem.empty(); ++ci) {
    const ShadowCurve& c = curves[ci];
    for (size_t k = 0; k < segment_count(c); ++k) {
      const uint32_t A = b.labels[ci].over[k], B = b.labels[ci].under[k];
      const glm::u32vec3 &ta = s.triangles[A], &tb = s.triangles[B];
      const dvec3 na = double(m.orientation[A]) * glm::cross(m.p[ta.y] - m.p[ta.x], m.p[ta.z] - m.p[ta.x]);
      const dvec3 nb = glm::cross(m.p[tb.y] - m.p[tb.x], m.p[tb.z] - m.p[tb.x]);
      const dvec3 d = c.points[seg_end_point(c, k)] - c.points[k];
      const double scale = glm::length(na) * glm::length(nb);
      if (scale > 0) chord_side[b.labels[ci].chord_of[k]] += glm::dot(na, glm::cross(nb, d)) / scale;
    }
  }
  bool sides_flip = false;
  for (size_t ci = 0; ci < curves.size() && b.problem.empty(); ++ci) {
    const ShadowCurve& c = curves[ci];
    Relation last{UINT32_MAX, UINT32_MAX, UINT32_MAX};
    for (size_t k = 0; k < segment_count(c); ++k) {
      const uint32_t A = b.labels[ci].over[k], B = b.labels[ci].under[k];
      const dvec3 p0 = c.points[k], p1 = c.points[seg_end_point(c, k)];
      // Front: the under side that the over sheet's (oriented) normal points to. The
      // chord's left and right (sides_at) are its faces as a whole, so the side is judged
      // for the whole chord: a chained double curve can step back along one short
      // segment, whose own direction would read the sides swapped.
      const bool front_left = chord_side[b.labels[ci].chord_of[k]] > 0;
      // One relation per piece of the segment between the triple points on it: where it
      // passes under a break of the over sheet or crosses another cut of the under one
      // (a coarse mesh puts several on one segment; the midpoint alone would miss pieces).
      splits.assign({0.0, 1.0});
      b.crossings_along(A, p0, p1, &splits);
      b.crossings_along(B, p0, p1, &splits);
      std::sort(splits.begin(), splits.end());
      const uint32_t chord = b.labels[ci].chord_of[k];
      const auto& segs = b.chords[chord].segs;
      const double seg_in_chord = double(std::find(segs.begin(), segs.end(), uint32_t(k)) - segs.begin());
      for (size_t i = 0; i + 1 < splits.size(); ++i) {
        // At a triple point the over sheet's break and the under sheet's other cut are one
        // point, found twice in floating point: the sliver between is no piece.
        if (!(splits[i + 1] - splits[i] > SPLIT_EPS)) continue;
        const double f = 0.5 * (splits[i] + splits[i + 1]);
        const dvec3 x = p0 + f * (p1 - p0);
        const uint32_t over = b.sheet_at(A, x);
        uint32_t left = 0, right = 0;
        if (!b.sides_at(B, chord, seg_in_chord + f, &left, &right)) left = right = b.sheet_at(B, x);
        const Relation r{over, front_left ? right : left, front_left ? left : right};
        // Along a double curve the over sheet's normal points to the same side of the under
        // sheet: two pieces in a row with the same three sheets and back and front swapped
        // mean a side was misread (seen in views near the axes: one segment of eighty), and
        // one such relation changes the group; the colourings, blind to the order, do not
        // show it, the Alexander polynomial does (the spun trefoil's came out 1).
        if (last.over == r.over && r.back != r.front && last.back == r.front && last.front == r.back)
          sides_flip = true;
        last = r;
        rels.push_back(r);
      }
    }
  }
  if (b.problem.empty() && sides_flip) {
    d.generic = false;
    d.problem = "not a generic view: the sides of the sheets read along a double curve swap from one piece to the "
                "next, so the relations read there are not the surface's";
    d.sheets = 0;
    return d;
  }
  if (!b.problem.empty()) {
    d.problem = b.problem;
    d.sheets = 0;
    return d;
  }
  std::sort(rels.begin(), rels.end());
  rels.erase(std::unique(rels.begin(), rels.end()), rels.end());
  d.relations = rels.size();
  d.sheet_of_triangle.resize(s.triangles.size());
  for (uint32_t t = 0; t < s.triangles.size(); ++t) {
    const glm::u32vec3& tr = s.triangles[t];
    d.sheet_of_triangle[t] = b.sheet_at(t, (m.p[tr.x] + m.p[tr.y] + m.p[tr.z]) / 3.0);
  }
  d.colourings = fox_colourings_3_5_7(rels, d.sheets);
  if (m.orientable) {
    std::string why;
    d.alexander = alexander(rels, d.sheets, &why);
    if (!why.empty()) d.problem = why;
  }
  if (!b.problem.empty()) d.problem = b.problem;
  return d;
}

SurfaceDiagram surface_diagram(const Surface& s, const View4& view, const SurfaceDiagramOptions& options) {
  ShadowOptions o;
  o.threads = options.threads;
  o.cancel = options.cancel;
  return surface_diagram(s, view, shadow_double_curves(s, view, o));
}

std::string SurfaceDiagram::curves_summary() const {
  std::string out = plural(closed_curves, "closed double curve", "closed double curves") + ", " +
                    plural(arcs, "arc", "arcs") + ", " + plural(triple_points, "triple point", "triple points") + ", " +
                    plural(branch_points, "branch point", "branch points");
  if (boundary_ends) out += ", " + plural(boundary_ends, "end", "ends") + " on the boundary";
  return out;
}

std::string SurfaceDiagram::invariants_summary() const {
  if (!has_invariants()) return problem.empty() ? "no invariants" : problem;
  std::string out = colourings_summary(colourings);
  if (alexander) out += "; Alexander " + (alexander->coeffs.empty() ? std::string("0") : knots::to_string(*alexander, "t"));
  out += "; " + plural(sheets, "sheet", "sheets");
  return out;
}

std::vector<glm::vec3> colouring_triangle_colours(const SurfaceDiagram& d, int* n_used) {
  if (!d.has_invariants()) return {};
  if (const FoxColourings* f = first_nontrivial(d.colourings); f && f->example.size() == d.sheets) {
    std::vector<glm::vec3> out;
    out.reserve(d.sheet_of_triangle.size());
    for (uint32_t sheet : d.sheet_of_triangle) out.push_back(fox_colour(sheet < f->example.size() ? f->example[sheet] : 0, f->n));
    if (n_used) *n_used = f->n;
    return out;
  }
  return {};
}

}  // namespace sb::core
