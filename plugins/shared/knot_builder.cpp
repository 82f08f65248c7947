#include "knot_builder.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "sb_math.h"

namespace sb::knots {

namespace {

using sb::math::TAU;

struct V2 {
  double x = 0, y = 0;
};
V2 operator+(V2 a, V2 b) { return {a.x + b.x, a.y + b.y}; }
V2 operator-(V2 a, V2 b) { return {a.x - b.x, a.y - b.y}; }
V2 operator*(double s, V2 a) { return {s * a.x, s * a.y}; }
double dot(V2 a, V2 b) { return a.x * b.x + a.y * b.y; }
double cross(V2 a, V2 b) { return a.x * b.y - a.y * b.x; }
double norm(V2 a) { return std::sqrt(dot(a, a)); }

// Distance from p to segment ab, and the closest point.
double point_segment(V2 p, V2 a, V2 b, V2* closest) {
  const V2 ab = b - a;
  const double l2 = dot(ab, ab);
  const double t = l2 > 0 ? std::clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  *closest = a + t * ab;
  return norm(p - *closest);
}

bool segments_cross(V2 a, V2 b, V2 c, V2 d) {
  const double d1 = cross(b - a, c - a), d2 = cross(b - a, d - a), d3 = cross(d - c, a - c), d4 = cross(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
}

// Proper crossings among closed 2D polylines: pairs of segments that cross at a point
// interior to both (segments meeting at a shared vertex are not counted).
size_t count_crossings(const std::vector<std::vector<V2>>& curves) {
  std::vector<std::pair<V2, V2>> segs;
  std::vector<std::pair<size_t, size_t>> id;  // (curve, index)
  for (size_t c = 0; c < curves.size(); ++c)
    for (size_t i = 0; i < curves[c].size(); ++i) {
      segs.emplace_back(curves[c][i], curves[c][(i + 1) % curves[c].size()]);
      id.emplace_back(c, i);
    }
  // Sweep over x: sort by left end, test against active segments.
  std::vector<size_t> order(segs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  const auto lo = [&](size_t i) { return std::min(segs[i].first.x, segs[i].second.x); };
  const auto hi = [&](size_t i) { return std::max(segs[i].first.x, segs[i].second.x); };
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return lo(a) < lo(b); });
  size_t n = 0;
  std::vector<size_t> active;
  for (size_t i : order) {
    active.erase(std::remove_if(active.begin(), active.end(), [&](size_t j) { return hi(j) < lo(i); }), active.end());
    for (size_t j : active) {
      if (id[i].first == id[j].first) {
        const size_t m = curves[id[i].first].size(), a = id[i].second, b = id[j].second;
        if ((a + 1) % m == b || (b + 1) % m == a || a == b) continue;
      }
      if (segments_cross(segs[i].first, segs[i].second, segs[j].first, segs[j].second)) ++n;
    }
    active.push_back(i);
  }
  return n;
}

}  // namespace

bool build_from_pd(const std::vector<std::array<int, 4>>& pd, uint32_t unknots, uint32_t points, BuiltLink* out,
                   std::string* error) {
  const auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  *out = BuiltLink{};
  const int n = static_cast<int>(pd.size());
  out->crossings = static_cast<uint32_t>(n);
  // Dart 4c + s is slot s of crossing c; partner: the other end of the same edge.
  std::vector<int> partner(4 * n, -1);
  {
    std::map<int, std::vector<int>> uses;
    for (int c = 0; c < n; ++c)
      for (int s = 0; s < 4; ++s) uses[pd[c][s]].push_back(4 * c + s);
    for (const auto& [label, ds] : uses) {
      if (ds.size() != 2) return fail("edge label " + std::to_string(label) + " is used " + std::to_string(ds.size()) +
                                      " times (a PD code uses each label exactly twice)");
      if (ds[0] == ds[1]) return fail("edge label " + std::to_string(label) + " joins a slot to itself");
      partner[ds[0]] = ds[1];
      partner[ds[1]] = ds[0];
    }
  }

  // Faces: leave each crossing by the slot after the one arrived at (counterclockwise).
  std::vector<int> face_of(4 * n, -1);
  std::vector<std::vector<int>> faces;  // darts, in order
  for (int d0 = 0; d0 < 4 * n; ++d0) {
    if (face_of[d0] >= 0) continue;
    faces.emplace_back();
    for (int d = d0; face_of[d] < 0;) {
      face_of[d] = static_cast<int>(faces.size()) - 1;
      faces.back().push_back(d);
      const int p = partner[d];
      d = 4 * (p / 4) + (p % 4 + 1) % 4;
    }
  }
  // Connected parts (by crossings), each checked by Euler's formula.
  std::vector<int> part(n, -1);
  int parts = 0;
  for (int c0 = 0; c0 < n; ++c0) {
    if (part[c0] >= 0) continue;
    std::vector<int> stack{c0};
    part[c0] = parts;
    while (!stack.empty()) {
      const int c = stack.back();
      stack.pop_back();
      for (int s = 0; s < 4; ++s)
        if (const int o = partner[4 * c + s] / 4; part[o] < 0) part[o] = parts, stack.push_back(o);
    }
    ++parts;
  }
  std::vector<int> part_crossings(parts, 0), part_faces(parts, 0);
  for (int c = 0; c < n; ++c) ++part_crossings[part[c]];
  for (const auto& f : faces) ++part_faces[part[f[0] / 4]];
  for (int q = 0; q < parts; ++q)
    if (part_faces[q] != part_crossings[q] + 2)
      return fail("the code is not a planar diagram: a part with " + std::to_string(part_crossings[q]) + " crossings has " +
                  std::to_string(part_faces[q]) + " faces where a planar one has " + std::to_string(part_crossings[q] + 2));

  // Vertices: crossing c is c; the edge at dart d has interior points near(d) (next to d's
  // crossing) and near(partner(d)). Face centres exist only in the layout below.
  std::vector<int> near(4 * n, -1);
  int nv = n;
  for (int d = 0; d < 4 * n; ++d)
    if (d < partner[d]) {
      near[d] = nv++;
      near[partner[d]] = nv++;
    }
  std::vector<V2> pos(nv);
  // Diagram edges between vertices: c - near(d) - near(partner d) - c'.
  std::vector<std::pair<int, int>> edges;
  for (int d = 0; d < 4 * n; ++d)
    if (d < partner[d]) {
      edges.emplace_back(d / 4, near[d]);
      edges.emplace_back(near[d], near[partner[d]]);
      edges.emplace_back(near[partner[d]], partner[d] / 4);
    }
  std::vector<int> vpart(nv);  // the connected part of each vertex
  for (int c = 0; c < n; ++c) vpart[c] = part[c];
  for (int d = 0; d < 4 * n; ++d) vpart[near[d]] = part[d / 4];

  double x_offset = 0;
  for (int q = 0; q < parts; ++q) {
    // Tutte: unknowns are this part's crossings, edge points and face centres.
    std::vector<int> fs;
    for (int f = 0; f < static_cast<int>(faces.size()); ++f)
      if (part[faces[f][0] / 4] == q) fs.push_back(f);
    int outer = fs[0];
    for (int f : fs)
      if (faces[f].size() > faces[outer].size()) outer = f;
    const auto boundary = [&](int f) {
      std::vector<int> b;
      for (int d : faces[f]) {
        b.push_back(d / 4);
        b.push_back(near[d]);
        b.push_back(near[partner[d]]);
      }
      return b;
    };
    // Local graph: part vertices + one centre per inner face.
    std::map<int, int> local;
    std::vector<int> global;
    for (int v = 0; v < nv; ++v)
      if (vpart[v] == q) local[v] = static_cast<int>(global.size()), global.push_back(v);
    const int centres = static_cast<int>(global.size());
    std::vector<std::vector<int>> adj(centres + fs.size());
    const auto link = [&](int a, int b) {
      if (a == b) return;
      if (std::find(adj[a].begin(), adj[a].end(), b) == adj[a].end()) adj[a].push_back(b), adj[b].push_back(a);
    };
    for (const auto& [a, b] : edges)
      if (vpart[a] == q) link(local[a], local[b]);
    int k = 0;
    for (int f : fs) {
      if (f != outer)
        for (int v : boundary(f)) link(centres + k, local[v]);
      ++k;
    }
    std::vector<V2> p(adj.size());
    std::vector<bool> fixed(adj.size(), false);
    {
      const std::vector<int> b = boundary(outer);
      for (size_t i = 0; i < b.size(); ++i) {
        const int v = local[b[i]];
        if (fixed[v]) continue;
        const double a = TAU * static_cast<double>(i) / static_cast<double>(b.size());
        p[v] = {std::cos(a), std::sin(a)};
        fixed[v] = true;
      }
    }
    // Gauss-Seidel with over-relaxation: the Laplacian system is symmetric positive definite.
    for (int it = 0; it < 4000; ++it) {
      double change = 0;
      for (size_t v = 0; v < adj.size(); ++v) {
        if (fixed[v] || adj[v].empty()) continue;
        V2 m;
        for (int u : adj[v]) m = m + p[u];
        m = (1.0 / static_cast<double>(adj[v].size())) * m;
        const V2 nw = p[v] + 1.7 * (m - p[v]);
        change = std::max(change, norm(nw - p[v]));
        p[v] = nw;
      }
      if (change < 1e-7) break;  // the relaxation below moves far more than this
    }
    // Mirror the drawing if the outer circle made the rotations clockwise: going round a
    // crossing by its slots turns once (2 pi) when counterclockwise, three times when not.
    {
      int ccw = 0;
      for (int c : global) {
        if (c >= n) continue;
        const V2 o = p[local[c]];
        double turn = 0;
        for (int s = 0; s < 4; ++s) {
          const V2 a = p[local[near[4 * c + s]]] - o, b = p[local[near[4 * c + (s + 1) % 4]]] - o;
          double t = std::atan2(cross(a, b), dot(a, b));
          if (t < 0) t += TAU;
          turn += t;
        }
        ccw += turn < 2 * TAU ? 1 : -1;
      }
      if (ccw < 0)
        for (V2& x : p) x.x = -x.x;
    }

    // Relax (PrEd): forces, each vertex's step capped below a third of its distance to
    // every edge it is not on (and each edge's ends below a third of the same distance),
    // so no vertex ever reaches an edge and the drawing stays planar.
    std::vector<std::pair<int, int>> e;
    for (const auto& [a, b] : edges)
      if (vpart[a] == q) e.emplace_back(local[a], local[b]);
    const int m = centres;
    double len = 0;
    for (const auto& [a, b] : e) len += norm(p[a] - p[b]);
    len /= std::max<size_t>(1, e.size());
    for (int v = 0; v < m; ++v) p[v] = (1.0 / len) * p[v];
    std::vector<std::vector<int>> nbr(m);
    for (const auto& [a, b] : e) nbr[a].push_back(b), nbr[b].push_back(a);
    const int iterations = 80;
    std::vector<V2> f(m);
    std::vector<double> cap(m);
    std::vector<size_t> cell_start, cell_fill;
    std::vector<int> cell_edges;
    for (int it = 0; it < iterations; ++it) {
      const double temp = 0.25 * (1.0 - static_cast<double>(it) / iterations) + 0.02;
      std::fill(f.begin(), f.end(), V2{});
      std::fill(cap.begin(), cap.end(), temp);
      for (const auto& [a, b] : e) {  // springs, rest length 1
        const V2 d = p[b] - p[a];
        const double l = norm(d);
        f[a] = f[a] + l * d;
        f[b] = f[b] - l * d;
      }
      for (int a = 0; a < m; ++a)
        for (int b = a + 1; b < m; ++b) {  // repulsion
          const V2 d = p[a] - p[b];
          const double l2 = std::max(dot(d, d), 1e-12);
          if (l2 > 9.0) continue;
          f[a] = f[a] + (1.0 / l2) * d;
          f[b] = f[b] - (1.0 / l2) * d;
        }
      // The unit grid over the drawing: each edge listed in every cell its box, grown by 1,
      // meets (counting sort, edges in index order within each cell).
      double grid_x0 = 1e300, grid_y0 = 1e300, gx1 = -1e300, gy1 = -1e300;
      for (int v = 0; v < m; ++v)
        grid_x0 = std::min(grid_x0, p[v].x), grid_y0 = std::min(grid_y0, p[v].y), gx1 = std::max(gx1, p[v].x),
        gy1 = std::max(gy1, p[v].y);
      // Cells of side at least 1 and at most 1024 a side, however large the drawing.
      const double grid_cell = std::max(1.0, std::max(gx1 - grid_x0, gy1 - grid_y0) / 1024.0);
      const long grid_w = static_cast<long>(std::floor((gx1 - grid_x0) / grid_cell)) + 1;
      const long grid_h = static_cast<long>(std::floor((gy1 - grid_y0) / grid_cell)) + 1;
      const auto cell_range = [&](double lo, double hi, double origin, long size, long* c0, long* c1) {
        *c0 = std::clamp(static_cast<long>(std::floor((lo - 1.0 - origin) / grid_cell)), 0L, size - 1);
        *c1 = std::clamp(static_cast<long>(std::floor((hi + 1.0 - origin) / grid_cell)), 0L, size - 1);
      };
      cell_start.assign(static_cast<size_t>(grid_w * grid_h) + 1, 0);
      for (int pass = 0; pass < 2; ++pass) {
        if (pass == 1) {
          for (size_t c = 1; c < cell_start.size(); ++c) cell_start[c] += cell_start[c - 1];
          cell_edges.assign(cell_start.back(), 0);
          cell_fill.assign(cell_start.begin(), cell_start.end() - 1);
        }
        for (size_t k = 0; k < e.size(); ++k) {
          const V2 a = p[e[k].first], b = p[e[k].second];
          long x0, x1, y0, y1;
          cell_range(std::min(a.x, b.x), std::max(a.x, b.x), grid_x0, grid_w, &x0, &x1);
          cell_range(std::min(a.y, b.y), std::max(a.y, b.y), grid_y0, grid_h, &y0, &y1);
          for (long y = y0; y <= y1; ++y)
            for (long x = x0; x <= x1; ++x) {
              const size_t c = static_cast<size_t>(y * grid_w + x);
              if (pass == 0)
                ++cell_start[c + 1];
              else
                cell_edges[cell_fill[c]++] = static_cast<int>(k);
            }
        }
      }
      for (int v = 0; v < m; ++v) {
        if (nbr[v].size() == 2) {  // bending: edge points towards their neighbours' midpoint
          const V2 mid = 0.5 * (p[nbr[v][0]] + p[nbr[v][1]]);
          f[v] = f[v] + 2.0 * (mid - p[v]);
        }
        if (global[v] < n) {  // straight through a crossing: each strand's two neighbours opposite
          const int c = global[v];
          for (int s = 0; s < 2; ++s) {
            const int a = local[near[4 * c + s]], b = local[near[4 * c + s + 2]];
            f[a] = f[a] + 1.0 * ((2.0 * p[v] - p[b]) - p[a]);
            f[b] = f[b] + 1.0 * ((2.0 * p[v] - p[a]) - p[b]);
          }
        }
        // Only edges within distance 1 act (force and cap alike: farther, the cap
        // (d - 0.02) / 3 exceeds every step's temperature), so a grid of unit cells
        // gives the same sums, in the same order, as the loop over every edge.
        const long gx = std::clamp(static_cast<long>(std::floor((p[v].x - grid_x0) / grid_cell)), 0L, grid_w - 1);
        const long gy = std::clamp(static_cast<long>(std::floor((p[v].y - grid_y0) / grid_cell)), 0L, grid_h - 1);
        const size_t cell = static_cast<size_t>(gy * grid_w + gx);
        for (size_t k = cell_start[cell]; k < cell_start[cell + 1]; ++k) {
          const auto& [a, b] = e[static_cast<size_t>(cell_edges[k])];
          if (a == v || b == v) continue;
          V2 c;
          const double d = std::max(point_segment(p[v], p[a], p[b], &c), 1e-12);
          if (d < 1.0) f[v] = f[v] + ((1.0 - d) * (1.0 - d) / d) * (p[v] - c);
          // Less than a third of the distance beyond a margin: the gap never closes below
          // the margin (a gap shrinking by thirds would reach rounding error).
          const double room = std::max(0.0, (d - 0.02) / 3.0);
          cap[v] = std::min(cap[v], room);
          cap[a] = std::min(cap[a], room);
          cap[b] = std::min(cap[b], room);
        }
      }
      for (int v = 0; v < m; ++v) {
        const double l = norm(f[v]);
        if (l > 0) p[v] = p[v] + (std::min(l * 0.1, cap[v]) / l) * f[v];
      }
    }
    double lo = 1e300, hi = -1e300;
    for (int v = 0; v < m; ++v) lo = std::min(lo, p[v].x), hi = std::max(hi, p[v].x);
    for (int v = 0; v < m; ++v) pos[global[v]] = {p[v].x - lo + x_offset, p[v].y};
    x_offset += hi - lo + 2.0;
  }

  // Components: walk forward along the under-strands (slot 0 -> 2); points and heights.
  std::vector<bool> used(4 * n, false);
  std::vector<std::vector<V2>> curves;
  std::vector<std::vector<double>> heights;  // per point: +1 over, -1 under, 0 between
  for (int pass = 0; pass < 2; ++pass)
    for (int d0 = 0; d0 < 4 * n; ++d0) {
      // Start where the under-strand leaves (slot 2); then anywhere (over-only components).
      if (used[d0] || (pass == 0 && d0 % 4 != 2)) continue;
      curves.emplace_back();
      heights.emplace_back();
      for (int d = d0; !used[d];) {
        const int c = d / 4;
        used[d] = used[4 * c + (d % 4 + 2) % 4] = true;
        curves.back().push_back(pos[c]);
        heights.back().push_back(d % 2 == 0 ? -1.0 : 1.0);
        curves.back().push_back(pos[near[d]]);
        heights.back().push_back(0);
        curves.back().push_back(pos[near[partner[d]]]);
        heights.back().push_back(0);
        const int arrive = partner[d];
        d = 4 * (arrive / 4) + (arrive % 4 + 2) % 4;
      }
    }
  // Smooth: corner cutting twice, except at the crossings themselves (where the strands
  // must still cross), kept only if no other crossing appears: the drawing's crossings are
  // exactly its n crossing vertices, shared by the two strands.
  const auto chaikin = [](const std::vector<V2>& c, const std::vector<double>& h, std::vector<V2>* oc,
                          std::vector<double>* oh) {
    oc->clear();
    oh->clear();
    for (size_t i = 0; i < c.size(); ++i) {
      const V2 a = c[i], b = c[(i + 1) % c.size()];
      const double ha = h[i], hb = h[(i + 1) % c.size()];
      if (ha == 1.0 || ha == -1.0) oc->push_back(a), oh->push_back(ha);  // a crossing stays
      oc->push_back(0.75 * a + 0.25 * b);
      oh->push_back(0.75 * ha + 0.25 * hb);
      oc->push_back(0.25 * a + 0.75 * b);
      oh->push_back(0.25 * ha + 0.75 * hb);
    }
  };
  if (count_crossings(curves) != 0) return fail("the layout of this diagram is not planar (a bug: please report the code)");
  for (int round = 0; round < 2; ++round) {
    std::vector<std::vector<V2>> nc(curves.size());
    std::vector<std::vector<double>> nh(curves.size());
    for (size_t i = 0; i < curves.size(); ++i) chaikin(curves[i], heights[i], &nc[i], &nh[i]);
    if (count_crossings(nc) != 0) break;
    curves.swap(nc);
    heights.swap(nh);
  }
  // Crossingless components: circles beside the rest.
  double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300;
  for (const auto& c : curves)
    for (V2 v : c) lo_x = std::min(lo_x, v.x), hi_x = std::max(hi_x, v.x), lo_y = std::min(lo_y, v.y), hi_y = std::max(hi_y, v.y);
  if (curves.empty()) lo_x = hi_x = lo_y = hi_y = 0;
  for (uint32_t u = 0; u < unknots; ++u) {
    curves.emplace_back();
    heights.emplace_back();
    const V2 c{hi_x + 2.0 + 3.0 * u, 0.5 * (lo_y + hi_y)};
    for (int i = 0; i < 24; ++i) {
      const double a = TAU * i / 24.0;
      curves.back().push_back(c + V2{std::cos(a), std::sin(a)});
      heights.back().push_back(0);
    }
    hi_x = c.x + 1.0;
  }
  if (curves.empty()) return fail("an empty diagram (no crossings and no components)");

  // Scale to radius 1.5 about the centre; heights as a fraction of the strand spacing.
  double cx = 0, cy = 0, count = 0;
  for (const auto& c : curves)
    for (V2 v : c) cx += v.x, cy += v.y, ++count;
  cx /= count, cy /= count;
  double r = 0;
  for (const auto& c : curves)
    for (V2 v : c) r = std::max(r, norm(v - V2{cx, cy}));
  const double scale = 1.5 / std::max(r, 1e-9);
  const double lift = 0.35;  // in layout units (edge points about 1 apart)
  const uint32_t per = std::max<uint32_t>(16, points / static_cast<uint32_t>(curves.size()));
  for (size_t i = 0; i < curves.size(); ++i) {
    // More points along the same polyline (never cutting its corners, so the drawing keeps
    // exactly its crossings): each segment gets points in proportion to its length.
    const auto& c = curves[i];
    const auto& h = heights[i];
    double total = 0;
    for (size_t j = 0; j < c.size(); ++j) total += norm(c[(j + 1) % c.size()] - c[j]);
    const double step = total / static_cast<double>(std::max<size_t>(per, c.size()));
    std::vector<double> xyz;
    xyz.reserve(3 * (per + c.size()));
    for (size_t j = 0; j < c.size(); ++j) {
      const V2 a = c[j], b = c[(j + 1) % c.size()];
      const double ha = h[j], hb = h[(j + 1) % c.size()];
      const int pieces = std::max(1, static_cast<int>(norm(b - a) / step));
      for (int k = 0; k < pieces; ++k) {
        const double u = static_cast<double>(k) / pieces;
        const V2 v = a + u * (b - a);
        xyz.push_back((v.x - cx) * scale);
        xyz.push_back((v.y - cy) * scale);
        xyz.push_back(((1 - u) * ha + u * hb) * lift * scale);
      }
    }
    out->components.push_back(std::move(xyz));
  }
  // The resampled drawing must still cross only at the crossing vertices.
  std::vector<std::vector<V2>> check;
  for (const auto& xyz : out->components) {
    check.emplace_back();
    for (size_t j = 0; j < xyz.size(); j += 3) check.back().push_back({xyz[j], xyz[j + 1]});
  }
  if (count_crossings(check) != 0)
    return fail("the layout of this diagram did not keep its " + std::to_string(n) + " crossings");
  return true;
}

}  // namespace sb::knots
