// The 4D world (thesis 5.3, 6.2, appendix 7).
//
// Index
//   [SECTION] Step bounds
//   [SECTION] Building bodies: masses, springs, elements, rigid frames
//   [SECTION] Integration: cloth [7.1-7.4], rigid bodies in R^4 x SO(4), the hand
//   [SECTION] Provot's dynamic inverse and the per-step motion clamp
//   [SECTION] Broad phase: pairs kept between steps (pair_cache.h)
//   [SECTION] Broad phase: pairs with rigid and fixed bodies, kept from the bodies' trees
//   [SECTION] Collision avoidance at thickness delta, with Coulomb friction (6.2.1.2)
//   [SECTION] The safety pass: no passage, by construction
//   [SECTION] Queries
//
// One step: integrate to proposed positions x1 from the valid state x0; clamp; take the
// pairs that may be within delta from the kept candidates (pair_cache.h) and, with a
// rigid or fixed body, from lists kept per pair of bodies and rebuilt from the bodies'
// trees (body_bvh.h); push apart
// pairs closer than delta (a few Gauss-Seidel sweeps); then certify every close pair over
// the whole step (see the safety pass) and undo the motion of any vertex or rigid body
// that cannot be certified. Everything is sequential in a fixed order, so the same inputs
// give the same bits.
#include "core/physics/world.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "core/physics/body_bvh.h"
#include "core/physics/pair_cache.h"
#include "core/proximity.h"

namespace sb::core::physics {

// [SECTION] Step bounds

double stable_step_t0(double mass, double stiffness) {
  if (!(stiffness > 0) || !(mass > 0)) return std::numeric_limits<double>::infinity();
  return M_PI * std::sqrt(mass / stiffness);  // [7.5]
}

double semi_implicit_step_bound(double mass, double stiffness_sum) {
  // Linear springs: the stiffness matrix K and M = diag(m). Gershgorin bounds the largest
  // eigenvalue of M^-1 K by 2 K_i / m_i at the worst particle i; semi-implicit Euler on
  // x'' = -w^2 x is stable iff w dt < 2, so dt < 2 / sqrt(2 K_i / m_i) is always stable.
  if (!(stiffness_sum > 0) || !(mass > 0)) return std::numeric_limits<double>::infinity();
  return std::sqrt(2.0 * mass / stiffness_sum);
}

namespace {

using glm::dmat4;
using glm::dvec4;

constexpr uint32_t NONE = UINT32_MAX;

[[gnu::always_inline]] inline double dist4(const dvec4& a, const dvec4& b) { return glm::length(a - b); }
// |each component| <= m (false for NaN and infinities).
bool within4(const dvec4& p, double m) {
  return std::abs(p.x) <= m && std::abs(p.y) <= m && std::abs(p.z) <= m && std::abs(p.w) <= m;
}
std::string range_text(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", m);
  return buf;
}
// lo <= v <= hi, else std::invalid_argument naming the parameter and its range.
void require_in(const char* what, double v, double lo, double hi) {
  if (!(v >= lo && v <= hi))
    throw std::invalid_argument(std::string(what) + " must be from " + range_text(lo) + " to " + range_text(hi) +
                                ", not " + range_text(v));
}

// Cyclic Jacobi on a symmetric 4x4: eigenvalues `d`, eigenvectors as the columns of `V`.
void jacobi4(dmat4 A, dvec4& d, dmat4& V) {
  V = dmat4(1.0);
  for (int sweep = 0; sweep < 64; ++sweep) {
    double off = 0;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) off += A[q][p] * A[q][p];
    if (off < 1e-300) break;
    for (int p = 0; p < 4; ++p)
      for (int q = p + 1; q < 4; ++q) {
        const double apq = A[q][p];
        if (std::fabs(apq) < 1e-300) continue;
        const double theta = (A[q][q] - A[p][p]) / (2 * apq);
        const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 4; ++k) {  // A <- A G (columns p, q)
          const double akp = A[p][k], akq = A[q][k];
          A[p][k] = c * akp - s * akq;
          A[q][k] = s * akp + c * akq;
        }
        for (int k = 0; k < 4; ++k) {  // A <- G^T A (rows p, q)
          const double apk = A[k][p], aqk = A[k][q];
          A[k][p] = c * apk - s * aqk;
          A[k][q] = s * apk + c * aqk;
        }
        for (int k = 0; k < 4; ++k) {
          const double vkp = V[p][k], vkq = V[q][k];
          V[p][k] = c * vkp - s * vkq;
          V[q][k] = s * vkp + c * vkq;
        }
      }
  }
  d = dvec4(A[0][0], A[1][1], A[2][2], A[3][3]);
}

// Gram-Schmidt on the columns: drift of R away from SO(4) stays at rounding level.
void orthonormalise(dmat4& R) {
  for (int c = 0; c < 4; ++c) {
    dvec4 v = R[c];
    for (int k = 0; k < c; ++k) v -= glm::dot(v, R[k]) * R[k];
    R[c] = v / glm::length(v);
  }
}

// The rotation (I - A/2)^-1 (I + A/2) for antisymmetric A: in SO(4) exactly (Cayley).
dmat4 cayley(const dmat4& A) {
  const dmat4 I(1.0);
  return glm::inverse(I - 0.5 * A) * (I + 0.5 * A);
}

double frobenius(const dmat4& A) {
  double s = 0;
  for (int c = 0; c < 4; ++c) s += glm::dot(A[c], A[c]);
  return std::sqrt(s);
}

struct Box {
  dvec4 lo{std::numeric_limits<double>::infinity()}, hi{-std::numeric_limits<double>::infinity()};
  void add(const dvec4& p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
};
// A lower bound of the distance between anything in a and anything in b (inline: the
// element bounds ask for it hundreds of thousands of times a second).
[[gnu::always_inline]] inline double box_distance(const Box& a, const Box& b) {
  const dvec4 gap = glm::max(glm::max(a.lo - b.hi, b.lo - a.hi), dvec4(0));
  return glm::length(gap);
}

}  // namespace

// [SECTION] Building bodies: masses, springs, elements, rigid frames

struct World::Impl {
  WorldParams params;

  struct Spring {
    uint32_t a, b;
    double rest, k;
    uint8_t kind;  // 0 structural, 1 shear, 2 bending
  };
  // A triangle (n = 3) or a curve segment (n = 2), global vertex indices.
  struct Element {
    uint32_t v[3];
    uint32_t edge[3];  // global edge ids (n of them for triangles, 1 for a segment)
    uint8_t n;
    uint32_t body;
  };
  struct Edge {
    uint32_t a, b, owner;  // owner: the element that generates this edge's pairs
  };
  struct Body {
    BodyParams p;
    uint32_t v0 = 0, vn = 0, e0 = 0, en = 0, s0 = 0, sn = 0;
    double self_delta = 0;  // avoidance distance between parts of this body
    double min_mass = 0, max_stiffness_sum = 0;
    double bound_mass = 0, bound_stiffness = 0;  // the particle with the largest K_i / m_i
    std::vector<dvec4> out;  // positions() view
    // Rigid: vertices x = c + R r, r in the principal frame of J.
    double mass = 0, r_max = 0;
    dvec4 J{0};  // principal second moments sum m r r^T
    dvec4 c{0}, c0{0}, P{0};
    dmat4 R{1.0}, R0{1.0}, L{0.0};  // L: world angular momentum bivector
    // This step's contact changes: dv, dW (momentum) and sv, sW (pose only) of the current
    // sweep, pv, pW the pose-only changes of the sweeps before.
    dvec4 dv{0}, pv{0}, sv{0};
    dmat4 dW{0.0}, pW{0.0}, sW{0.0};
    dvec4 v_c{0};
    dmat4 W{0.0};  // world angular velocity used for this step's pose
    std::vector<dvec4> r;
    bool reverted = false;
    uint32_t ce0 = 0;  // deformable: its first element in the pair cache's numbering
    uint64_t ver = 1;  // rigid: changes whenever x or this sweep's changes do (cur()'s memo)
    uint64_t posed = 0;  // rigid: the ver of its last pose (pos())
    bool stale = false;  // rigid: x[i] holds that pose only where x_posed_[i] says so
  };

  std::vector<Body> bodies;
  // Flat per-vertex arrays over all bodies.
  // x: mutable for pos(), which fills in a rigid vertex's x from its body's new pose when
  // first read (x_posed_: the pose each x[i] holds).
  mutable std::vector<dvec4> x;
  std::vector<dvec4> x0, v, f;
  mutable std::vector<uint64_t> x_posed_;
  std::vector<double> m, inv_m;
  std::vector<uint32_t> body_of, owner_of;
  std::vector<uint8_t> touched, reverted;
  std::vector<Spring> springs;
  std::vector<Element> elems;
  std::vector<Edge> edges;

  // Broad phase: the pairs of deformable bodies (a cloth's own, cloth with cloth) kept
  // between steps with certified distance budgets; every pair with a rigid or fixed body
  // found each step through the bodies' trees (see near_pairs).
  PairCache cache_;
  std::vector<uint32_t> cache_elem_;  // the cache's element -> the world's
  uint32_t cache_bodies_ = 0;
  std::vector<BodyBvh> trees_;        // per body, in its frame (rigid: r; else the world)

  struct Grab {
    bool on = false;
    uint32_t body = 0, vertex = 0;
    dvec4 target{0};
    double k = 0;
    dvec4 force_on_body{0};
  } grab;

  Stats stats;

  bool movable(uint32_t b) const {
    const Material mt = bodies[b].p.material;
    return mt != Material::Fixed;
  }
  bool rigid(uint32_t b) const { return bodies[b].p.material == Material::Rigid; }
  bool deformable(uint32_t b) const {
    const Material mt = bodies[b].p.material;
    return mt == Material::Cloth || mt == Material::Immersion;
  }
  bool self_colliding(uint32_t b) const { return bodies[b].p.material == Material::Cloth; }
  double max_motion() const { return 0.5 * params.thickness; }

  void check_params(const BodyParams& p) const {
    using L = Limits;
    require_in("density [kg/su^2]", p.density, L::min_density, L::max_density);
    require_in("stiffness [N/su]", p.stiffness, 0, L::max_stiffness);
    require_in("shear stiffness [N/su]", p.shear_stiffness, 0, L::max_stiffness);
    require_in("bending stiffness [N/su]", p.bend_stiffness, 0, L::max_stiffness);
    require_in("damping [1/s]", p.damping, 0, L::max_damping);
    require_in("friction", p.friction, 0, L::max_friction);
    require_in("tau_c", p.tau_c, 0, L::max_tau_c);
  }

  size_t add(const std::vector<dvec4>& pos, const std::vector<glm::u32vec3>& tris, bool curve, bool closed,
             const Surface* grid, const BodyParams& p) {
    check_params(p);
    const uint32_t nv = uint32_t(pos.size());
    for (const auto& q : pos)
      if (!within4(q, Limits::max_coordinate))
        throw std::invalid_argument("a vertex position is not finite or beyond " + range_text(Limits::max_coordinate) +
                                    " [su]");
    for (const auto& t : tris)
      if (t.x >= nv || t.y >= nv || t.z >= nv) throw std::invalid_argument("triangle index out of range");
    Body b;
    b.p = p;
    b.v0 = uint32_t(x.size());
    b.vn = nv;
    b.e0 = uint32_t(elems.size());
    b.s0 = uint32_t(springs.size());
    const uint32_t id = uint32_t(bodies.size());
    const uint32_t o = b.v0;

    // Lumped masses: a third of each triangle's area, half of each segment's length.
    std::vector<double> mass(nv, 0.0);
    std::vector<Element> new_elems;
    std::vector<Edge> new_edges;
    std::unordered_map<uint64_t, uint32_t> edge_id;
    std::vector<std::array<uint32_t, 2>> edge_tris;  // adjacent triangle elements, NONE if absent
    auto edge_of = [&](uint32_t a, uint32_t c, uint32_t elem) {
      const uint64_t key = (uint64_t(std::min(a, c)) << 32) | std::max(a, c);
      auto [it, fresh] = edge_id.emplace(key, uint32_t(new_edges.size()));
      if (fresh) {
        new_edges.push_back({o + std::min(a, c), o + std::max(a, c), elem});
        edge_tris.push_back({elem, NONE});
      } else if (edge_tris[it->second][1] == NONE) {
        edge_tris[it->second][1] = elem;
      }
      return it->second;
    };
    const uint32_t ge0 = uint32_t(edges.size());
    if (curve) {
      const uint32_t ns = nv < 2 ? 0 : (closed && nv > 2 ? nv : nv - 1);
      for (uint32_t i = 0; i < ns; ++i) {
        const uint32_t a = i, c = (i + 1) % nv;
        const double len = dist4(pos[a], pos[c]);
        mass[a] += 0.5 * p.density * len;
        mass[c] += 0.5 * p.density * len;
        Element e{{o + a, o + c, NONE}, {NONE, NONE, NONE}, 2, id};
        const uint32_t elem = b.e0 + uint32_t(new_elems.size());
        e.edge[0] = ge0 + edge_of(a, c, elem);
        new_elems.push_back(e);
      }
    } else {
      for (const auto& t : tris) {
        if (t.x == t.y || t.y == t.z || t.x == t.z) continue;  // degenerate by index: no area, no element
        const dvec4 e1 = pos[t.y] - pos[t.x], e2 = pos[t.z] - pos[t.x];
        const double g = glm::dot(e1, e1) * glm::dot(e2, e2) - glm::dot(e1, e2) * glm::dot(e1, e2);
        const double area = 0.5 * std::sqrt(std::max(g, 0.0));
        for (uint32_t k : {t.x, t.y, t.z}) mass[k] += p.density * area / 3;
        Element e{{o + t.x, o + t.y, o + t.z}, {NONE, NONE, NONE}, 3, id};
        const uint32_t elem = b.e0 + uint32_t(new_elems.size());
        e.edge[0] = ge0 + edge_of(t.x, t.y, elem);
        e.edge[1] = ge0 + edge_of(t.y, t.z, elem);
        e.edge[2] = ge0 + edge_of(t.z, t.x, elem);
        new_elems.push_back(e);
      }
    }
    double total = 0;
    for (double q : mass) total += q;
    const double fallback = nv ? std::max(total / nv, 1e-12) : 1.0;
    for (double& q : mass)
      if (!(q > 0)) q = fallback;  // isolated vertices: collide, carry the mean mass

    // Springs [7.2]: a grid gets the thesis' structural, shear and bending springs; any
    // other mesh its edges (structural) and the opposite vertices of each pair of
    // triangles sharing an edge (bending); a curve its segments and every second point.
    std::vector<Spring> new_springs;
    auto spring = [&](uint32_t a, uint32_t c, double k, uint8_t kind) {
      if (a == c || !(k > 0)) return;
      new_springs.push_back({o + a, o + c, dist4(pos[a], pos[c]), k, kind});
    };
    if (p.material == Material::Cloth || p.material == Material::Immersion) {
      if (curve) {
        for (const auto& e : new_edges) spring(e.a - o, e.b - o, p.stiffness, 0);
        const uint32_t nb = nv < 3 ? 0 : (closed ? nv : nv - 2);
        for (uint32_t i = 0; i < nb; ++i) spring(i, (i + 2) % nv, p.bend_stiffness, 2);
      } else if (grid && grid->grid_u >= 2 && grid->grid_v >= 2 && uint64_t(grid->grid_u) * grid->grid_v == nv) {
        const int U = int(grid->grid_u), V = int(grid->grid_v);
        auto at = [&](int i, int j, uint32_t& out) {
          if (grid->wrap_u) i = ((i % U) + U) % U;
          if (grid->wrap_v) j = ((j % V) + V) % V;
          if (i < 0 || i >= U || j < 0 || j >= V) return false;
          out = uint32_t(j * U + i);
          return true;
        };
        for (int j = 0; j < V; ++j)
          for (int i = 0; i < U; ++i) {
            uint32_t a, c, d, e;
            at(i, j, a);
            if (at(i + 1, j, c)) spring(a, c, p.stiffness, 0);
            if (at(i, j + 1, c)) spring(a, c, p.stiffness, 0);
            if (at(i + 1, j + 1, c)) spring(a, c, p.shear_stiffness, 1);
            if (at(i + 1, j, d) && at(i, j + 1, e)) spring(d, e, p.shear_stiffness, 1);
            if (at(i + 2, j, c)) spring(a, c, p.bend_stiffness, 2);
            if (at(i, j + 2, c)) spring(a, c, p.bend_stiffness, 2);
          }
      } else {
        for (const auto& e : new_edges) spring(e.a - o, e.b - o, p.stiffness, 0);
        for (size_t k = 0; k < new_edges.size(); ++k) {
          if (edge_tris[k][1] == NONE) continue;
          uint32_t opp[2];
          for (int s = 0; s < 2; ++s) {
            const Element& t = new_elems[edge_tris[k][s] - b.e0];
            opp[s] = t.v[0];
            for (uint32_t q : t.v)
              if (q != new_edges[k].a && q != new_edges[k].b) opp[s] = q;
          }
          spring(opp[0] - o, opp[1] - o, p.bend_stiffness, 2);
        }
      }
    }

    // Avoidance distance inside one cloth: at most delta, and well below its shortest
    // edge, so that near neighbours at rest are not pushed apart.
    double min_edge = std::numeric_limits<double>::infinity();
    for (const auto& e : new_edges) {
      const double len = dist4(pos[e.a - o], pos[e.b - o]);
      if (len > 0) min_edge = std::min(min_edge, len);
    }
    b.self_delta = std::min(params.thickness, 0.3 * min_edge);

    // Stable step data [7.5]: lightest particle, stiffest particle (sum of its springs).
    std::vector<double> ksum(nv, 0.0);
    for (const auto& s : new_springs) {
      ksum[s.a - o] += s.k;
      ksum[s.b - o] += s.k;
    }
    b.min_mass = nv ? *std::min_element(mass.begin(), mass.end()) : 0;
    for (uint32_t i = 0; i < nv; ++i) b.max_stiffness_sum = std::max(b.max_stiffness_sum, ksum[i]);
    // The particle that bounds the step is the one with the largest K_i / m_i.
    double worst = 0, worst_m = b.min_mass, worst_k = 0;
    for (uint32_t i = 0; i < nv; ++i)
      if (ksum[i] / mass[i] > worst) {
        worst = ksum[i] / mass[i];
        worst_m = mass[i];
        worst_k = ksum[i];
      }
    b.bound_mass = worst_m;
    b.bound_stiffness = worst_k;

    // Rigid frame: centre of mass, J = sum m r r^T diagonalised.
    if (p.material == Material::Rigid) {
      dvec4 com(0);
      for (uint32_t i = 0; i < nv; ++i) com += mass[i] * pos[i];
      com /= total > 0 ? total : 1.0;
      dmat4 J(0.0);
      for (uint32_t i = 0; i < nv; ++i) J += mass[i] * glm::outerProduct(pos[i] - com, pos[i] - com);
      dvec4 d;
      dmat4 Vm;
      jacobi4(J, d, Vm);
      if (glm::determinant(Vm) < 0) Vm[3] = -Vm[3];
      b.mass = total > 0 ? total : 1.0;
      b.J = glm::max(d, dvec4(0));
      b.c = b.c0 = com;
      b.R = b.R0 = Vm;
      b.r.resize(nv);
      for (uint32_t i = 0; i < nv; ++i) {
        b.r[i] = glm::transpose(Vm) * (pos[i] - com);
        b.r_max = std::max(b.r_max, glm::length(b.r[i]));
      }
    }

    // Commit (nothing above touched the world's arrays).
    for (uint32_t i = 0; i < nv; ++i) {
      x.push_back(pos[i]);
      x0.push_back(pos[i]);
      v.push_back(dvec4(0));
      f.push_back(dvec4(0));
      m.push_back(mass[i]);
      inv_m.push_back(1.0 / mass[i]);
      body_of.push_back(id);
      owner_of.push_back(NONE);
      touched.push_back(0);
      reverted.push_back(0);
      cur_ver_.push_back(0);
      cur_x_.push_back(pos[i]);
      x_posed_.push_back(0);
    }
    for (const auto& e : new_elems) {
      for (uint8_t k = 0; k < e.n; ++k)
        if (owner_of[e.v[k]] == NONE) owner_of[e.v[k]] = b.e0 + uint32_t(&e - new_elems.data());
      elems.push_back(e);
    }
    for (const auto& e : new_edges) edges.push_back(e);
    for (const auto& s : new_springs) springs.push_back(s);
    b.en = uint32_t(new_elems.size());
    b.sn = uint32_t(new_springs.size());
    b.out = pos;
    // A tree over the elements in the body's frame: a rigid body's r (built once, never
    // refitted), the world for a fixed one. A deformable body's, at rest, is not queried:
    // its pairs with a solid body are listed element by element in the solid's tree.
    std::vector<BodyBvh::Box> boxes(new_elems.size());
    for (size_t k = 0; k < new_elems.size(); ++k) {
      Box bx;
      for (uint8_t q = 0; q < new_elems[k].n; ++q) {
        const uint32_t lv = new_elems[k].v[q] - o;
        bx.add(p.material == Material::Rigid ? b.r[lv] : pos[lv]);
      }
      boxes[k] = {bx.lo, bx.hi};
    }
    trees_.emplace_back();
    trees_.back().build(boxes);
    // A rigid element's centroid and radius about it in the body's frame: the kept pairs
    // bound its motion by the carried centroid's (kept pairs, entry_motion()).
    for (size_t k = 0; k < new_elems.size(); ++k) {
      dvec4 c(0);
      double rho = 0;
      if (p.material == Material::Rigid) {
        for (uint8_t q = 0; q < new_elems[k].n; ++q) c += b.r[new_elems[k].v[q] - o];
        c /= double(new_elems[k].n);
        for (uint8_t q = 0; q < new_elems[k].n; ++q) rho = std::max(rho, dist4(b.r[new_elems[k].v[q] - o], c));
      }
      elem_c_.push_back(c);
      elem_rho_.push_back(rho);
    }
    if (p.material == Material::Cloth || p.material == Material::Immersion) {
      b.ce0 = uint32_t(cache_elem_.size());
      std::vector<PairCache::Elem> pe;
      for (const auto& e : new_elems) pe.push_back({{e.v[0], e.v[1], e.v[2]}, e.n, cache_bodies_});
      for (uint32_t k = 0; k < new_elems.size(); ++k) cache_elem_.push_back(b.e0 + k);
      cache_.set_thickness(params.thickness);
      cache_.add_body(true, p.material == Material::Cloth, b.self_delta, b.v0, nv, pe, x);
      ++cache_bodies_;
    }
    bodies.push_back(std::move(b));
    body_box_.resize(bodies.size());
    pending_.resize(bodies.size());
    return id;
  }

  // [SECTION] Integration: cloth [7.1-7.4], rigid bodies in R^4 x SO(4), the hand

  // World angular velocity from world angular momentum: in the principal frame,
  // L = W J + J W reads L_ij = W_ij (J_i + J_j). A pair of zero moments (a flat body has
  // no extent across its plane) carries no rotation in that plane.
  dmat4 omega_world(const Body& b, const dmat4& Lw, const dmat4& R) const {
    const dmat4 Lb = glm::transpose(R) * Lw * R;
    dmat4 Ob(0.0);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) {
        const double s = b.J[r] + b.J[c];
        if (r != c && s > 1e-300) Ob[c][r] = Lb[c][r] / s;
      }
    return R * Ob * glm::transpose(R);
  }
  static dmat4 wedge(const dvec4& force, const dvec4& r) {  // the bivector f r^T - r f^T
    return glm::outerProduct(force, r) - glm::outerProduct(r, force);
  }
  // A rigid body's new pose (c, R) reaches x lazily: a step poses each link three or four
  // times (integration, each sweep that pushed it), and its sweeps read a few hundred of
  // its vertices, so x[i] is computed when first read (pos()) and the whole body only
  // once, before the safety pass (pose_all()). The same expression c + R r either way, so
  // the same bits as posing every vertex each time.
  void pose(Body& b) {
    b.ver = ++ver_;
    b.posed = b.ver;
    b.stale = true;
  }
  void pose_all() {
    for (Body& b : bodies) {
      if (!b.stale) continue;
      b.stale = false;
      // The pose in locals: stores to x could alias b's members, so the loop would reload
      // R and c for every vertex (the same operations either way, so the same bits).
      const dmat4 R = b.R;
      const dvec4 c = b.c;
      const dvec4* r = b.r.data();
      dvec4* out = x.data() + b.v0;
      for (uint32_t i = 0, n = b.vn; i < n; ++i) out[i] = c + R * r[i];
    }
  }
  // Vertex i's position x[i], a rigid body's posed now if its pose changed since (x of
  // every other body is always up to date: never stale).
  [[gnu::always_inline]] const dvec4& pos(uint32_t i) const {
    const Body& b = bodies[body_of[i]];
    if (!b.stale || x_posed_[i] == b.posed) [[likely]]
      return x[i];
    return pos_update(i, b);
  }
  [[gnu::noinline]] const dvec4& pos_update(uint32_t i, const Body& b) const {
    x_posed_[i] = b.posed;
    return x[i] = b.c + b.R * b.r[i - b.v0];
  }
  double rigid_kinetic(const Body& b) const {
    const dmat4 Lb = glm::transpose(b.R) * b.L * b.R;
    double e = 0.5 * glm::dot(b.P, b.P) / b.mass;
    for (int c = 0; c < 4; ++c)
      for (int r = c + 1; r < 4; ++r) {
        const double s = b.J[r] + b.J[c];
        if (s > 1e-300) e += 0.5 * Lb[c][r] * Lb[c][r] / s;
      }
    return e;
  }
  // The body-frame angular velocity of the rank-2 bivector f r^T - r f^T (world): with fb =
  // R^T f, rb = R^T r its body components are w_ij = fb_i rb_j - rb_i fb_j, and W_ij =
  // w_ij / (J_i + J_j) as in omega_world (no two matrix products for the carry into the
  // body frame).
  static dmat4 omega_body_wedge(const Body& b, const dvec4& fb, const dvec4& rb) {
    dmat4 Ob(0.0);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) {
        const double s = b.J[r] + b.J[c];
        if (r != c && s > 1e-300) Ob[c][r] = (fb[r] * rb[c] - rb[r] * fb[c]) / s;
      }
    return Ob;
  }
  static dvec4 to_body(const Body& b, const dvec4& v) {
    return dvec4(glm::dot(b.R[0], v), glm::dot(b.R[1], v), glm::dot(b.R[2], v), glm::dot(b.R[3], v));
  }
  // Inverse effective mass of rigid body b at offset r along unit n: 1 / m + n . (W r), W
  // the angular velocity of the bivector n r^T - r n^T, which in the body frame is the sum
  // over the planes ij of w_ij^2 / (J_i + J_j) (w as in omega_body_wedge).
  double rigid_inv_mass(const Body& b, const dvec4& r, const dvec4& n) const {
    const dvec4 nb = to_body(b, n), rb = to_body(b, r);
    double k = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const double s = b.J[i] + b.J[j];
        if (!(s > 1e-300)) continue;
        const double w = nb[i] * rb[j] - rb[i] * nb[j];
        k += w * w / s;
      }
    return 1.0 / b.mass + k;
  }

  void integrate() {
    const double dt = params.dt;
    const dvec4 g = params.gravity;
    grab.force_on_body = dvec4(0);
    for (uint32_t bi = 0; bi < bodies.size(); ++bi) {
      Body& b = bodies[bi];
      if (b.p.material == Material::Fixed) continue;
      if (b.p.material == Material::Rigid) {
        dvec4 F = b.mass * g;
        dmat4 T(0.0);
        b.W = omega_world(b, b.L, b.R);
        b.v_c = b.P / b.mass;
        if (grab.on && grab.body == bi) {
          const dvec4 xr = x0[b.v0 + grab.vertex], r = xr - b.c;  // x0: this step's start
          const double inv = rigid_inv_mass(b, r, glm::length(grab.target - xr) > 0
                                                      ? glm::normalize(grab.target - xr)
                                                      : dvec4(0, 1, 0, 0));
          const double m_eff = 1.0 / std::max(inv, 1e-300);
          // Explicit spring: stiffness capped where it would be unstable at this dt.
          const double k = std::min(grab.k, 0.25 * m_eff / (dt * dt));
          const double cd = std::sqrt(k * m_eff);
          const dvec4 Fg = k * (grab.target - xr) - cd * (b.v_c + b.W * r);
          grab.force_on_body = Fg;
          F += Fg;
          T += wedge(Fg, r);
        }
        b.P += dt * F;
        b.L += dt * T;
        if (b.p.damping > 0) {
          const double s = 1.0 / (1.0 + b.p.damping * dt);
          b.P *= s;
          b.L *= s;
        }
        b.v_c = b.P / b.mass;
        b.W = omega_world(b, b.L, b.R);
        const double reach = (glm::length(b.v_c) + frobenius(b.W) * b.r_max) * dt;
        if (reach > max_motion()) {  // a speed limit: the motion per step stays under delta / 2
          const double s = max_motion() / reach;
          b.P *= s;
          b.L *= s;
          b.v_c *= s;
          b.W *= s;
        }
        b.c0 = b.c;
        b.R0 = b.R;
        b.dv = b.pv = b.sv = dvec4(0);
        b.dW = b.pW = b.sW = dmat4(0.0);
        repose(b);
        continue;
      }
      // Cloth and immersion: F = springs [7.2] + damping [7.3] + gravity.
      const uint32_t e = b.v0 + b.vn;
      const double C = b.p.damping;
      for (uint32_t i = b.v0; i < e; ++i) f[i] = m[i] * (g - C * v[i]);
      for (uint32_t s = b.s0; s < b.s0 + b.sn; ++s) {
        const Spring& sp = springs[s];
        const dvec4 d = x[sp.b] - x[sp.a];
        const double l = glm::length(d);
        if (!(l > 0)) continue;
        const dvec4 fa = (sp.k * (l - sp.rest) / l) * d;
        f[sp.a] += fa;
        f[sp.b] -= fa;
      }
      const uint32_t gi = (grab.on && grab.body == bi) ? b.v0 + grab.vertex : NONE;
      for (uint32_t i = b.v0; i < e; ++i) {
        if (i == gi) {
          // The hand's spring, implicit in the vertex (stable for any stiffness):
          // v' (1 + dt^2 k/m + dt c/m) = v + dt/m (F + k (target - x)).
          const double k = grab.k, cd = 2 * std::sqrt(k * m[i]);
          const dvec4 vn = (v[i] + dt * inv_m[i] * (f[i] + k * (grab.target - x[i]))) /
                           (1 + dt * dt * k * inv_m[i] + dt * cd * inv_m[i]);
          grab.force_on_body = k * (grab.target - x[i] - dt * vn) - cd * vn;
          v[i] = vn;
          x[i] += dt * vn;
          continue;
        }
        if (params.integrator == Integrator::SemiImplicitEuler) {  // [7.4] as printed: v first
          v[i] += dt * inv_m[i] * f[i];
          x[i] += dt * v[i];
        } else {  // forward Euler: the position moves with the old velocity
          x[i] += dt * v[i];
          v[i] += dt * inv_m[i] * f[i];
        }
      }
    }
  }

  // Rigid pose from c0, R0 and this step's velocities (momentum, plus pose-only changes).
  void repose(Body& b) {
    const double dt = params.dt;
    b.c = b.c0 + dt * (b.v_c + b.pv);
    // Second order in the orientation: the angular velocity the momentum gives at the
    // half-step orientation (W at R0 alone drifts the kinetic energy by ~2% over 10 s).
    const dmat4 Rh = cayley(0.5 * dt * (b.W + b.pW)) * b.R0;
    const dmat4 Wh = omega_world(b, b.L, Rh) + (b.W - omega_world(b, b.L, b.R0));
    b.R = cayley(dt * (Wh + b.pW)) * b.R0;
    orthonormalise(b.R);
    pose(b);
  }

  // The sweeps' pushes on a rigid body add up over its many contact pairs (thousands
  // along a link resting on a link): the speed limit of integrate() applied again to the
  // step's whole motion, velocity first, then the pose-only part, so that no vertex
  // moves further than delta / 2 in the step (what the safety pass then certifies).
  void limit_rigid_reach() {
    const double dt = params.dt, lim = max_motion();
    for (Body& b : bodies) {
      if (b.p.material != Material::Rigid) continue;
      double rv = dt * (glm::length(b.v_c) + frobenius(b.W) * b.r_max);
      const double rp = dt * (glm::length(b.pv) + frobenius(b.pW) * b.r_max);
      if (!(rv + rp > lim)) continue;
      if (rv > lim) {
        const double s = lim / rv;
        b.P *= s;
        b.L *= s;
        b.v_c *= s;
        b.W *= s;
        rv = lim;
      }
      const double s = rp > 0 ? std::max(0.0, lim - rv) / rp : 0.0;
      b.pv *= s;
      b.pW *= s;
      repose(b);
    }
  }

  // [SECTION] Provot's dynamic inverse and the per-step motion clamp

  void provot_and_clamp() {
    const double dt = params.dt, smax = max_motion();
    for (const Body& b : bodies) {
      if (!deformable(uint32_t(&b - bodies.data()))) continue;
      const double tau = b.p.tau_c;
      if (tau > 0 && std::isfinite(tau)) {
        // Bending springs shorten legitimately when cloth folds: only an immersion (where
        // creases are the failure the rule prevents, 7.2.3.2) clamps them too.
        const bool bend_too = b.p.material == Material::Immersion;
        for (uint32_t s = b.s0; s < b.s0 + b.sn; ++s) {
          const Spring& sp = springs[s];
          if (sp.kind == 2 && !bend_too) continue;
          const dvec4 d = x[sp.b] - x[sp.a];
          const double l = glm::length(d);
          if (!(l > 0) || !(sp.rest > 0)) continue;
          const double lo = sp.rest * (1 - tau), hi = sp.rest * (1 + tau);
          if (l >= lo && l <= hi) continue;
          const double target = l > hi ? hi : lo;
          // Both ends loose: each moves half way; the grabbed end is held (7.2.3.2).
          const bool ga = grab.on && sp.a == bodies[grab.body].v0 + grab.vertex;
          const bool gb = grab.on && sp.b == bodies[grab.body].v0 + grab.vertex;
          if (ga && gb) continue;
          const dvec4 corr = (l - target) / l * d;
          if (ga) {
            x[sp.b] -= corr;
          } else if (gb) {
            x[sp.a] += corr;
          } else {
            x[sp.a] += 0.5 * corr;
            x[sp.b] -= 0.5 * corr;
          }
          touched[sp.a] = touched[sp.b] = 1;
        }
      }
      for (uint32_t i = b.v0; i < b.v0 + b.vn; ++i) {
        const dvec4 d = x[i] - x0[i];
        const double l = glm::length(d);
        if (l > smax) {  // per-step motion clamped (6.2.1.2)
          x[i] = x0[i] + (smax / l) * d;
          touched[i] = 1;
        }
        if (touched[i]) v[i] = (x[i] - x0[i]) / dt;
      }
    }
  }

  // [SECTION] Broad phase: pairs kept between steps (pair_cache.h)

  double pair_delta(uint32_t ea, uint32_t eb) const {
    const uint32_t ba = elems[ea].body, bb = elems[eb].body;
    return ba == bb ? bodies[ba].self_delta : params.thickness;
  }
  Box elem_box(const std::vector<dvec4>& pos, uint32_t e) const {
    Box b;
    for (uint8_t k = 0; k < elems[e].n; ++k) b.add(pos[elems[e].v[k]]);
    return b;
  }
  Box elem_box_pos(uint32_t e) const {  // elem_box(x, e) through pos()
    Box b;
    for (uint8_t k = 0; k < elems[e].n; ++k) b.add(pos(elems[e].v[k]));
    return b;
  }

  // [SECTION] Broad phase: pairs with rigid and fixed bodies, kept from the bodies' trees
  //
  // A rigid body's elements never change in its frame (r), so its tree is built once; a
  // fixed body's once in the world. For two solid bodies, one tree's boxes are carried into
  // the other's frame by the rigid motion between them; a deformable body's elements are
  // each looked up in the solid's tree by their box in its frame. The pairs of leaves that
  // come within the threshold are then tested in the world with the element lower bounds. A pair never reported is farther than the threshold: the
  // carried boxes contain the carried elements, and the threshold is widened for the
  // rounding of the frames (near_margin). The pairs found are kept per pair of bodies
  // (KeptPairs) with distance keys and served to every query until the bodies' relative
  // motion since then leaves the list's skin (docs/PHYSICS.md, "Pairs with a rigid or
  // fixed body").

  std::vector<Box> body_box_;      // each body's world box at this query
  BodyBvh::Stack stack_;
  // A pair the contact sweep looks at: world elements, a lower bound of their distance at
  // the sweep's start, and where its kept key is (to tighten it), with its motion bound.
  struct Near {
    uint32_t a, b;
    double lb;
    uint32_t sp, entry;
  };
  std::vector<Near> near_c_;                           // the contact sweep's
  std::vector<std::pair<uint32_t, uint32_t>> near_s_;  // the safety pass's
  std::vector<double> body_motion_;                    // largest vertex motion this step
  bool body_motion_stale_ = true;                      // motion_ changed since it was taken

  // The element pairs of each pair of bodies with a rigid or fixed one, kept between
  // queries (KeptPairs). H hosts the traversal (a non-rigid body if there is one), G is
  // carried into H's frame. Motion since the reference: a rigid G against a rigid or fixed
  // H, the change of the carry (M, t) of G into H's frame, times G's radius; a deformable
  // D against a solid S, each of D's vertices' displacement in S's frame (S's r for a
  // rigid S, the world for a fixed one).
  static constexpr uint32_t kEpochs = 8;  // recent states a rigid pair remembers
  struct SolidPair {
    uint32_t A, B, H, G;
    bool swap;              // H = B: the trees' (i, j) are (B's, A's)
    uint32_t D = NONE, S = NONE;  // the deformable and the solid body, if one is deformable
    KeptPairs list;
    BodyBvh::Carry ref;        // rigid G: its carry into H's frame at the reference
    // Deformable D: each element's vertices in S's frame at the element's own reference
    // (3 slots an element; a segment's first two): the rebuild's, or its last re-listing's.
    std::vector<dvec4> e_ref;
    // Deformable D: its vertices in S's frame at this query, and at each of the last
    // kEpochs queries (epoch e in slot e % kEpochs).
    std::vector<dvec4> y_now;
    std::array<std::vector<dvec4>, kEpochs> y_ring;
    double margin = 0;         // rounding margin at this query
    // This query's number (epoch). Rigid G: this query's change of the carry since the
    // reference (dM = M - M_ref, dt = t - t_ref, dm >= |dM|_2), and since each of the
    // last kEpochs queries (epoch e in slot e % kEpochs: the carry then, the change
    // since, |change|_F).
    uint32_t epoch = 0;
    dmat4 dM{0.0};
    dvec4 dt{0};
    double dm = 0;
    std::array<dmat4, kEpochs> ring_M{}, ring_dM{};
    std::array<dvec4, kEpochs> ring_t{}, ring_dt{};
    std::array<double, kEpochs> ring_f{};
    // Rigid G: the entries that may come within `part_need` while the carry stays within
    // `part_tau` of its value at the partition (part_M, part_t); the others are not
    // looked at until then (their bound at the partition exceeded part_need + part_tau).
    // Rigid G: this query's motion bounds since the reference of any point of G and of
    // any point of a near element (list.near()), and the least of each near element's
    // reach (list.near_reach()) less its motion.
    // near_slack may be a lower bound of it (near_slack_exact false), from the near
    // elements' largest radius about G's centre (near_radius) and their least reach.
    double body_mot = 0, near_slack = 0;
    bool near_slack_exact = false;
    double near_radius = 0, near_reach_min = 0;
    bool part_valid = false;
    double part_need = 0, part_tau = 0;
    dmat4 part_M{1.0};
    dvec4 part_t{0};
    std::vector<uint32_t> active;
    double part_need_s = 0;          // delta at the partition
    std::vector<uint32_t> active_s;  // the active entries whose bound was within part_need_s + part_tau
    // Rigid G: each element's motion bound at this query (entry_motion, since_epoch per
    // epoch slot), computed once per element of G and shared by all its entries (an
    // element of G has a dozen or more partners in a resting contact), kept by its place
    // in the list's near() (a list's hundred or so elements' memos lie together): valid
    // while the stamp equals mgen, which changes with the carry changes and the margin.
    uint64_t mgen = 0;
    struct Memo {
      uint64_t gen;
      double v;
    };
    mutable std::vector<Memo> mref, mep;
    // Deformable D: each element's displacement since each epoch slot (since_epoch), once
    // per element and query (a cloth element lying on a body has a dozen or more entries).
    mutable std::vector<Memo> dep;
    // Two solid bodies: per entry, what its last look found. n: the unit direction (from
    // A's element towards B's) whose projection gap gave the pair's last bound at cur()
    // (zero: none yet); the gap along it where the elements are now is a lower bound
    // again (any unit direction gives one), and after the small motion of a sweep or a
    // step nearly as tight as the full bound, for a fraction of its cost (dir_gap_cur).
    // pushed: the feature tests pushed the pair apart (it rests in contact: the next look
    // goes to them straight away).
    struct Look {
      dvec4 n{0};
      bool pushed = false;
    };
    std::vector<Look> look;
  };
  std::vector<SolidPair> solid_;
  std::vector<dvec4> elem_c_;     // rigid: each element's centroid in the body's frame
  std::vector<double> elem_rho_;  // and its radius about it
  uint32_t solid_bodies_ = 0;     // bodies when solid_ was laid out
  std::vector<double> emot_;      // deformable D: each element's motion bound at this query
  uint64_t solid_rebuilds_ = 0, solid_looked_ = 0, solid_exact_ = 0, solid_relists_ = 0, solid_relisted_ = 0;
  uint64_t mot_gen_ = 0;  // SolidPair::mgen's source (unique over all pairs)
  // A rigid G's motion caches, one per near element of its list (Entry::jn), their stamps
  // out of date.
  void new_motion(SolidPair& sp) {
    sp.mgen = ++mot_gen_;
    const size_t n = sp.list.near().size();
    if (sp.mref.size() != n) {
      sp.mref.assign(n, {0, 0.0});
      sp.mep.assign(n * kEpochs, {0, 0.0});
    }
  }
  // Skin of the kept lists: pairs within the query's need + skin at the reference are
  // kept, and the list serves until the motion since then passes the skin.
  double skin() const { return params.thickness; }

  // The motion from body b's tree frame to the world: p -> R p + c (rigid), identity else.
  BodyBvh::Carry frame(uint32_t bi) const {
    BodyBvh::Carry c;
    if (!rigid(bi)) return c;
    c.M = bodies[bi].R;
    c.t = bodies[bi].c;
    c.identity = false;
    return c;
  }
  // G's tree frame into H's: R_H^T (R_G p + c_G - c_H) for a rigid H.
  BodyBvh::Carry carry_of(const SolidPair& sp) const {
    BodyBvh::Carry c = frame(sp.G);
    if (rigid(sp.H)) {
      const dmat4 Rt = glm::transpose(bodies[sp.H].R);
      c.M = Rt * c.M;
      c.t = Rt * (c.t - bodies[sp.H].c);
      c.identity = false;
    }
    return c;
  }
  // Vertex i of the deformable body in solid S's frame.
  dvec4 in_solid(uint32_t S, const dvec4& p) const {
    if (!rigid(S)) return p;
    return glm::transpose(bodies[S].R) * (p - bodies[S].c);
  }
  // Rounding of poses and frames, far below any threshold: world positions are c + R r
  // to a few ulps of their magnitude, and so are the carried boxes.
  static double near_margin(const Box& a, const Box& b) {
    double s = 1;
    for (int k = 0; k < 4; ++k) s = std::max({s, std::abs(a.lo[k]), std::abs(a.hi[k]), std::abs(b.lo[k]), std::abs(b.hi[k])});
    return 1e-9 * s;
  }
  void layout_solid() {
    solid_.clear();
    const uint32_t nb = uint32_t(bodies.size());
    for (uint32_t A = 0; A < nb; ++A)
      for (uint32_t B = A + 1; B < nb; ++B) {
        if (deformable(A) && deformable(B)) continue;  // the pair cache's
        if (!movable(A) && !movable(B)) continue;
        if (trees_[A].empty() || trees_[B].empty()) continue;
        SolidPair sp;
        sp.A = A;
        sp.B = B;
        sp.swap = rigid(A) && !rigid(B);
        sp.H = sp.swap ? B : A;
        sp.G = sp.swap ? A : B;
        if (deformable(A) || deformable(B)) {
          sp.D = deformable(A) ? A : B;
          sp.S = deformable(A) ? B : A;
        }
        solid_.push_back(std::move(sp));
      }
    solid_bodies_ = nb;
  }
  // The largest motion bound of any pair of sp's list since its reference (margin
  // included); a rigid G's changes since the reference, a deformable D's per element
  // into emot_.
  double solid_motion(SolidPair& sp, double margin) {
    if (!sp.list.valid() && sp.D == NONE) return std::numeric_limits<double>::infinity();
    if (sp.D == NONE) {
      const BodyBvh::Carry c = carry_of(sp);
      sp.dM = c.M - sp.ref.M;
      sp.dt = c.t - sp.ref.t;
      sp.dm = KeptPairs::norm2_bound(sp.dM);
      // A lower bound of near_slack(), taken exactly only when it does not suffice
      // (solid_covers()).
      sp.near_slack = sp.near_reach_min - (near_bound(sp, sp.dt, sp.dm) + margin);
      sp.near_slack_exact = false;
      new_motion(sp);
      return sp.body_mot = sp.dm * bodies[sp.G].r_max + glm::length(sp.dt) + margin;
    }
    const Body& d = bodies[sp.D];
    sp.y_now.resize(d.vn);
    for (uint32_t i = 0; i < d.vn; ++i) sp.y_now[i] = in_solid(sp.S, x[d.v0 + i]);
    // Each element's vertices' largest displacement since the element's reference (the
    // square root of the largest square: the same bits as the largest distance).
    emot_.resize(d.en);
    if (!sp.list.valid()) return std::numeric_limits<double>::infinity();  // no references yet
    double worst = 0;
    for (uint32_t k = 0; k < d.en; ++k) {
      const Element& e = elems[d.e0 + k];
      const dvec4* ref = &sp.e_ref[3 * size_t(k)];
      double q = 0;
      for (uint8_t j = 0; j < e.n; ++j) {
        const dvec4 u = sp.y_now[e.v[j] - d.v0] - ref[j];
        q = std::max(q, glm::dot(u, u));
      }
      worst = std::max(worst, emot_[k] = std::sqrt(q) + margin);
    }
    return worst;
  }
  // The least, over the near elements of G, of its reach less the motion of its points
  // since the reference (margin added to each motion).
  double near_slack(SolidPair& sp, double margin) {
    const uint32_t eg = bodies[sp.G].e0;
    const std::vector<uint32_t>& nr = sp.list.near();
    const std::vector<double>& rc = sp.list.near_reach();
    double s = std::numeric_limits<double>::infinity();
    for (size_t n = 0; n < nr.size(); ++n) {
      const double mo = KeptPairs::element_motion(sp.dM, sp.dt, sp.dm, elem_c_[eg + nr[n]], elem_rho_[eg + nr[n]]) + margin;
      s = std::min(s, rc[n] - mo);
    }
    return s;
  }
  // An upper bound of every near element's element_motion() under (dM, dt, dm >= |dM|_2),
  // so a test it passes the exact one passes too.
  static double near_bound(const SolidPair& sp, const dvec4& dt, double dm) {
    return KeptPairs::elements_motion(dt, dm, sp.near_radius);
  }
  // After a rebuild of a rigid G's list: near_bound()'s radius and near_slack()'s least reach.
  void near_extent(SolidPair& sp) {
    const uint32_t eg = bodies[sp.G].e0;
    sp.near_radius = 0;
    sp.near_reach_min = std::numeric_limits<double>::infinity();
    for (size_t n = 0; n < sp.list.near().size(); ++n) {
      const uint32_t e = eg + sp.list.near()[n];
      sp.near_radius = std::max(sp.near_radius, glm::length(elem_c_[e]) + elem_rho_[e]);
      sp.near_reach_min = std::min(sp.near_reach_min, sp.list.near_reach()[n]);
    }
  }
  // The largest motion of a point of a near element of G under the change (dM, dt).
  double near_motion(const SolidPair& sp, const dmat4& dM, const dvec4& dt, double dm) const {
    const uint32_t eg = bodies[sp.G].e0;
    double m = 0;
    for (uint32_t j : sp.list.near()) m = std::max(m, KeptPairs::element_motion(dM, dt, dm, elem_c_[eg + j], elem_rho_[eg + j]));
    return m;
  }
  // Whether sp's list holds every pair within need now (after solid_motion()). A rigid
  // G: an element of G that was near (list.near()) moved at most its near_reach() less
  // near_slack since the reference, and its unlisted pairs were farther than its
  // near_reach() then; any other element was
  // farther than far from all of H then and moved at most body_mot. A deformable D: each
  // element's unlisted pairs were farther than its elem_reach() at its reference, and it
  // has moved at most emot_ since; the elements that this no longer covers go into
  // relist_ (with those within delta / 2 of it).
  std::vector<uint32_t> relist_;
  bool solid_covers(SolidPair& sp, double need) {
    if (sp.D != NONE) {
      relist_.clear();
      if (!sp.list.valid()) {  // every element listed afresh
        ++solid_rebuilds_;
        sp.list.start_local(bodies[sp.D].en);
        sp.e_ref.resize(3 * size_t(bodies[sp.D].en));
        sp.look.clear();
        for (uint32_t k = 0; k < bodies[sp.D].en; ++k) relist_.push_back(k);
        return false;
      }
      const std::vector<double>& er = sp.list.elem_reach();
      bool covered = true;
      for (uint32_t k = 0; k < er.size() && covered; ++k) covered = er[k] - emot_[k] >= need;
      if (covered) return true;
      // A re-listing costs a pass over the list: the elements within delta / 2 of leaving
      // their reach come along, so that they do not each cost one of their own soon after.
      for (uint32_t k = 0; k < er.size(); ++k)
        if (!(er[k] - emot_[k] >= need + 0.5 * params.thickness)) relist_.push_back(k);
      return false;
    }
    if (!sp.list.valid()) return false;
    if (!(sp.near_slack >= need) && !sp.near_slack_exact) {
      sp.near_slack = near_slack(sp, sp.margin);
      sp.near_slack_exact = true;
    }
    return sp.list.far() - sp.body_mot >= need && sp.near_slack >= need;
  }
  // A rigid pair's new epoch (this query): the carry now, and its change since each
  // remembered epoch.
  void solid_epoch(SolidPair& sp) {
    if (sp.D != NONE) {  // after solid_motion(): D's vertices now
      sp.y_ring[++sp.epoch % kEpochs] = sp.y_now;
      sp.mgen = ++mot_gen_;  // the displacements since each epoch are this query's from here on
      sp.dep.resize(size_t(bodies[sp.D].en) * kEpochs, {0, 0.0});
      return;
    }
    const BodyBvh::Carry c = carry_of(sp);
    const uint32_t e = ++sp.epoch, s = e % kEpochs;
    new_motion(sp);
    sp.ring_M[s] = c.M;
    sp.ring_t[s] = c.t;
    for (uint32_t k = 0; k < kEpochs; ++k) {
      sp.ring_dM[k] = c.M - sp.ring_M[k];
      sp.ring_dt[k] = c.t - sp.ring_t[k];
      sp.ring_f[k] = frobenius(sp.ring_dM[k]);
    }
  }
  // Two solid bodies' list built afresh at the present poses (a deformable body's is built
  // element by element: solid_relist()).
  void solid_rebuild(SolidPair& sp, double reach, double margin) {
    ++solid_rebuilds_;
    sp.part_valid = false;
    sp.ref = carry_of(sp);
    const uint32_t eh = bodies[sp.H].e0, eg = bodies[sp.G].e0;
    // The epoch the entries are measured at: this query's (solid_epoch() comes next). A
    // rigid G's near elements reach 2 delta further: the rest of G may then turn about
    // the contact (a link swinging on a link) by that much before the list is rebuilt.
    const double far = reach + 2 * params.thickness;
    old_dir_.clear();
    if (sp.look.size() == sp.list.entries().size())
      for (size_t qi = 0; qi < sp.look.size(); ++qi)
        if (sp.look[qi].n != dvec4(0) || sp.look[qi].pushed)
          old_dir_.push_back({entry_key(sp, sp.list.entries()[qi]), sp.look[qi]});
    // Two solid bodies: the full bound only for pairs that cheaper bounds (the carried
    // boxes' gap, then the elements' boxes and centroid line) leave within the contact
    // sweeps' need + delta / 2. A pair beyond it is outside the sweeps' active entries
    // (near_pairs(): bound within need + delta / 4) until it has come delta / 4 closer, and
    // a sweep's look measures it afresh; meanwhile its key is the looser lower bound (any
    // lower bound serves), and it is listed when that bound is within reach.
    const double tight = std::min(reach, 1.5 * params.thickness + max_motion());
    sp.list.rebuild(trees_[sp.H], trees_[sp.G], carry_of(sp), reach, far, margin, sp.swap, sp.epoch + 1, stack_,
                    [&](uint32_t i, uint32_t j, double boxes) {
                      return boxes > tight ? boxes : lower_bound_x(eh + i, eg + j, tight);
                    });
    near_extent(sp);
    carry_looks(sp);
  }
  // Element k of the deformable D: its reference is where it is now (S's frame).
  void take_ref(SolidPair& sp, uint32_t k) {
    const Body& d = bodies[sp.D];
    const Element& e = elems[d.e0 + k];
    for (uint8_t j = 0; j < 3; ++j) sp.e_ref[3 * size_t(k) + j] = in_solid(sp.S, x[e.v[std::min<uint8_t>(j, e.n - 1)]]);
  }
  // A deformable D's elements in relist_ (after solid_covers()) re-listed where they are
  // now, each at a reference of its own: their pairs with S that S's tree finds within
  // reach of the element's box in S's frame (its vertices there, widened by the margin for
  // the rounding of the frame), each listed when its lower bound is within reach
  // (docs/PHYSICS.md, "Re-listing a deformable body's elements"). The rest of the list,
  // and each entry's look, stay (a look belongs to its two elements).
  void solid_relist(SolidPair& sp, double reach, double margin) {
    ++solid_relists_;
    solid_relisted_ += relist_.size();
    const Body& d = bodies[sp.D];
    const bool d_is_a = sp.D == sp.H;
    const uint32_t eh = bodies[sp.H].e0, eg = bodies[sp.G].e0;
    for (const uint32_t k : relist_) {
      take_ref(sp, k);
      emot_[k] = margin;  // solid_motion()'s value now: no displacement since the reference
    }
    // The looks of the re-listed elements' old entries, by pair (the list's order).
    const auto& old = sp.list.entries();
    old_dir_.clear();
    mark_.assign(d.en, 0);
    for (const uint32_t k : relist_) mark_[k] = 1;
    for (size_t qi = 0; qi < old.size(); ++qi)
      if (mark_[d_is_a ? old[qi].i : old[qi].j] && (sp.look[qi].n != dvec4(0) || sp.look[qi].pushed))
        old_dir_.push_back({entry_key(sp, old[qi]), sp.look[qi]});
    sp.list.relist(
        trees_[sp.S], d_is_a, sp.swap, relist_,
        [&](uint32_t k) {
          const Element& e = elems[d.e0 + k];
          BodyBvh::Box b{sp.y_now[e.v[0] - d.v0], sp.y_now[e.v[0] - d.v0]};
          for (uint8_t j = 1; j < e.n; ++j) {
            b.lo = glm::min(b.lo, sp.y_now[e.v[j] - d.v0]);
            b.hi = glm::max(b.hi, sp.y_now[e.v[j] - d.v0]);
          }
          return BodyBvh::Box{b.lo - dvec4(margin), b.hi + dvec4(margin)};
        },
        reach, reach, margin, sp.epoch + 1, stack_, [&](uint32_t i, uint32_t j, double boxes) {
          // Tight keys up to reach (every entry of a deformable D is looked at each query;
          // keys of the boxes' gap beyond 2 delta cost more later looks than they spare).
          return boxes > reach ? boxes : lower_bound_x(eh + i, eg + j, reach);
        });
    look_.swap(sp.look);
    sp.look.resize(sp.list.entries().size());
    const std::vector<uint32_t>& from = sp.list.old_of();
    size_t o = 0;
    for (size_t qi = 0; qi < from.size(); ++qi) {
      if (from[qi] != UINT32_MAX) {
        sp.look[qi] = look_[from[qi]];
        continue;
      }
      const uint64_t key = entry_key(sp, sp.list.entries()[qi]);
      while (o < old_dir_.size() && old_dir_[o].first < key) ++o;
      sp.look[qi] = o < old_dir_.size() && old_dir_[o].first == key ? old_dir_[o].second : SolidPair::Look{};
    }
  }
  std::vector<uint8_t> mark_;          // solid_relist()'s scratch: per element of D, re-listed
  std::vector<SolidPair::Look> look_;  // and the old list's looks
  // After a rebuild of two solid bodies' list: each new entry takes what the old list
  // held for the same two elements (a direction of those elements, whichever list it
  // sits in), else nothing. Both lists are in the same order (by element of H, then G,
  // or the reverse), so one merge finds them.
  std::vector<std::pair<uint64_t, SolidPair::Look>> old_dir_;  // scratch: (key, look) of the old list
  static uint64_t entry_key(const SolidPair& sp, const KeptPairs::Entry& q) {
    return sp.swap ? (uint64_t(q.j) << 32 | q.i) : (uint64_t(q.i) << 32 | q.j);
  }
  void carry_looks(SolidPair& sp) {
    const auto& list = sp.list.entries();
    sp.look.resize(list.size());
    size_t o = 0;
    for (size_t qi = 0; qi < list.size(); ++qi) {
      const uint64_t key = entry_key(sp, list[qi]);
      while (o < old_dir_.size() && old_dir_[o].first < key) ++o;
      sp.look[qi] = o < old_dir_.size() && old_dir_[o].first == key ? old_dir_[o].second : SolidPair::Look{};
    }
  }
  // World elements (of A, of B) of entry q of sp's list, and its motion bound now.
  std::pair<uint32_t, uint32_t> solid_elems(const SolidPair& sp, const KeptPairs::Entry& q) const {
    const uint32_t eh = bodies[sp.H].e0 + q.i, eg = bodies[sp.G].e0 + q.j;
    return sp.swap ? std::pair{eg, eh} : std::pair{eh, eg};
  }
  // A lower bound of entry q's distance now (this query's positions). A rigid G's
  // element: its points p = o + u (o its centroid in G's frame, |u| <= rho) moved by
  // |dM p + dt| <= |dM o + dt| + |dM|_2 rho since the reference, and likewise since
  // the entry's epoch if the pair still remembers it; mo: the first of those bounds.
  bool recent(const SolidPair& sp, const KeptPairs::Entry& q) const { return sp.epoch - q.epoch < kEpochs; }
  double since_epoch(const SolidPair& sp, const KeptPairs::Entry& q) const {
    if (sp.D != NONE) {  // the largest displacement of the D element's vertices since then
      const Body& d = bodies[sp.D];
      const uint32_t ed = sp.D == sp.H ? q.i : q.j, s = q.epoch % kEpochs;
      SolidPair::Memo& mm = sp.dep[size_t(ed) * kEpochs + s];
      if (mm.gen != sp.mgen) {
        const Element& el = elems[d.e0 + ed];
        const std::vector<dvec4>& y = sp.y_ring[s];
        double m = 0;
        for (uint8_t k = 0; k < el.n; ++k) m = std::max(m, dist4(sp.y_now[el.v[k] - d.v0], y[el.v[k] - d.v0]));
        mm.gen = sp.mgen;
        mm.v = m + sp.margin;
      }
      return mm.v;
    }
    const uint32_t e = bodies[sp.G].e0 + q.j, s = q.epoch % kEpochs, c = q.jn * kEpochs + s;
    SolidPair::Memo& mm = sp.mep[c];
    if (mm.gen != sp.mgen) {
      mm.gen = sp.mgen;
      mm.v = KeptPairs::element_motion(sp.ring_dM[s], sp.ring_dt[s], sp.ring_f[s], elem_c_[e], elem_rho_[e]) + sp.margin;
    }
    return mm.v;
  }
  double entry_motion(const SolidPair& sp, const KeptPairs::Entry& q) const {
    if (sp.D == NONE) {
      SolidPair::Memo& mm = sp.mref[q.jn];
      if (mm.gen != sp.mgen) {
        const uint32_t e = bodies[sp.G].e0 + q.j;
        mm.gen = sp.mgen;
        mm.v = KeptPairs::element_motion(sp.dM, sp.dt, sp.dm, elem_c_[e], elem_rho_[e]) + sp.margin;
      }
      return mm.v;
    }
    return emot_[sp.D == sp.H ? q.i : q.j];
  }
  // need: the caller's threshold; the bound since the reference (and mo) only when the
  // bound since the entry's epoch is below it (mo is then NaN).
  double entry_bound(const SolidPair& sp, const KeptPairs::Entry& q, double need, double& mo) const {
    double l = -std::numeric_limits<double>::infinity();
    if (recent(sp, q)) {
      l = q.ke - since_epoch(sp, q);
      if (l > need) {
        mo = NAN;
        return l;
      }
    }
    mo = entry_motion(sp, q);
    return std::max(l, q.k - mo);
  }
  // Entry q measured at this query's positions: a lower bound l of its distance there
  // (mo: its motion bound since the reference) tightens both keys.
  void measured(SolidPair& sp, KeptPairs::Entry& q, double l, double mo) {
    if (std::isnan(mo)) mo = entry_motion(sp, q);  // entry_bound() did not need it
    const bool r = recent(sp, q);
    tighten_keys(q, l, mo, sp.margin, r, r ? q.ke - since_epoch(sp, q) : 0.0, sp.epoch);
  }
  // measured()'s update from its parts: mo, the motion since the reference; le, the epoch
  // key's bound now (read only when recent); epoch, this query's.
  static void tighten_keys(KeptPairs::Entry& q, double l, double mo, double margin, bool recent, double le,
                           uint32_t epoch) {
    q.k = std::max(q.k, l - mo);
    const double fresh = l - margin;
    if (!recent || fresh > le) {
      q.ke = fresh;
      q.epoch = epoch;
    }
  }
  // For every pair of bodies with a rigid or fixed body (not two fixed), the element pairs
  // that may need a look: `safety` false, the contact sweep's (a lower bound below
  // delta + delta / 2, into near_c_); true, the safety pass's (not certified by
  // d1 >= delta / 4 and d1 > the pair's motion, into near_s_). Both from the kept lists,
  // rebuilt at the present positions when their motion since the reference leaves less
  // than the query needs.
  void near_pairs(bool safety) {
    near_c_.clear();
    near_s_.clear();
    direct_.clear();
    const uint32_t nb = uint32_t(bodies.size());
    // The trees hold only pairs with a rigid or fixed body: a world of cloths has none.
    bool any_solid = false;
    for (uint32_t bi = 0; bi < nb; ++bi) any_solid = any_solid || !deformable(bi);
    if (!any_solid) return;
    if (solid_bodies_ != nb) layout_solid();
    const double delta = params.thickness, floor = 0.25 * delta;
    if (safety && body_motion_stale_) take_body_motion();
    for (uint32_t bi = 0; bi < nb; ++bi) {
      const Body& b = bodies[bi];
      Box bx;
      if (rigid(bi)) {
        bx.lo = b.c - dvec4(b.r_max);
        bx.hi = b.c + dvec4(b.r_max);
      } else if (!trees_[bi].empty() && !deformable(bi)) {
        bx.lo = trees_[bi].root().lo;
        bx.hi = trees_[bi].root().hi;
      } else {
        for (uint32_t i = b.v0; i < b.v0 + b.vn; ++i) bx.add(x[i]);
      }
      body_box_[bi] = bx;
    }
    for (uint32_t si = 0; si < solid_.size(); ++si) {
      SolidPair& sp = solid_[si];
      const double margin = sp.margin = near_margin(body_box_[sp.A], body_box_[sp.B]);
      if (sp.D == NONE) new_motion(sp);  // the margin enters every motion bound
      // A rigid body's bound in place of its largest motion decides as that would while the
      // two sum below the floor (need is the floor then, and every key at least the floor
      // exceeds the pair's motion): else both bodies' motions are taken.
      if (safety && !(body_motion_[sp.A] + body_motion_[sp.B] < floor)) {
        body_motion_exact(sp.A);
        body_motion_exact(sp.B);
      }
      const double need = safety ? std::max(floor, body_motion_[sp.A] + body_motion_[sp.B]) : delta + max_motion();
      // Bodies apart: no pair within need now (the list, if any, keeps its reference).
      if (box_distance(body_box_[sp.A], body_box_[sp.B]) > need + margin) continue;
      solid_motion(sp, margin);
      if (!solid_covers(sp, need)) {
        const double reach = std::max(need, delta + max_motion()) + skin();
        if (sp.D != NONE) {  // only the elements that left their reach
          solid_relist(sp, reach, margin);
        } else {
          solid_rebuild(sp, reach, margin);
          solid_motion(sp, margin);
        }
      }
      const double need_c = delta + max_motion();
      auto& list = sp.list.entries();
      solid_epoch(sp);
      if (sp.D == NONE) {
        // The entries that may matter until the carry moves part_tau from here.
        const BodyBvh::Carry c = carry_of(sp);
        // Every entry's element of G is near: it moved at most this since the partition.
        const dmat4 dMp = c.M - sp.part_M;
        const dvec4 dtp = c.t - sp.part_t;
        const double dmp = KeptPairs::norm2_bound(dMp);
        // near_bound() first: when it leaves the entries within part_tau, so does the exact.
        const double rough = near_bound(sp, dtp, dmp) + margin;
        const double since = rough <= sp.part_tau ? rough : near_motion(sp, dMp, dtp, dmp) + margin;
        if (!sp.part_valid || since > sp.part_tau || need > sp.part_need) {
          sp.part_valid = true;
          sp.part_need = std::max(need, need_c);
          sp.part_tau = 0.25 * delta;
          sp.part_M = c.M;
          sp.part_t = c.t;
          sp.active.clear();
          sp.active_s.clear();
          sp.part_need_s = delta;
          const double cut = sp.part_need + sp.part_tau + margin, cut_s = sp.part_need_s + sp.part_tau + margin;
          const KeyView kv = key_view(sp);  // entry_bound(), written out for the whole list
          for (uint32_t qi = 0; qi < list.size(); ++qi) {
            if (const double l = key_bound(kv, list[qi], cut); l <= cut) {
              sp.active.push_back(qi);
              if (l <= cut_s) sp.active_s.push_back(qi);
            }
          }
        }
      } else {  // a deformable D: every entry
        sp.active.resize(list.size());
        for (uint32_t qi = 0; qi < list.size(); ++qi) sp.active[qi] = qi;
      }
      if (!safety && sp.D == NONE) {
        direct_.push_back(si);  // its candidates below, or in contact_sweep()
        continue;
      }
      // The safety pass: every entry's pair moved at most the two bodies' largest motion.
      const double pm_body = safety ? body_motion_[sp.A] + body_motion_[sp.B] : 0.0;
      const KeyView kv = sp.D == NONE ? key_view(sp) : KeyView{};
      // A safety query needs at most delta (each body moves at most delta / 2 a step): the
      // entries whose bound exceeded part_need_s + part_tau at the partition are then
      // certified as the others beyond part_need are (they are still beyond part_need_s).
      const bool safety_subset = safety && sp.D == NONE && need <= sp.part_need_s;
      for (const uint32_t qi : safety_subset ? sp.active_s : sp.active) {
        KeptPairs::Entry& q = list[qi];
        double mo;
        if (safety) {
          // Certified by the bodies' motion already (then also by the pair's, which is at
          // most that): the elements' own motions are not needed.
          const double lk = sp.D == NONE ? key_bound(kv, q, std::max(floor, pm_body))
                                         : entry_bound(sp, q, std::max(floor, pm_body), mo);
          if (lk >= floor && lk > pm_body) continue;
        }
        const auto [ea, eb] = solid_elems(sp, q);
        const double pm = safety ? elem_motion(ea) + elem_motion(eb) : 0.0;
        // A lower bound of the pair's distance now.
        const double lk = entry_bound(sp, q, safety ? std::max(floor, pm) : need_c, mo);
        if (!safety) {
          // An epoch key halfway through the ring moves to this query's epoch (its bound now,
          // less the margin): a pair that no sweep measures (its bound within 1.5 delta, but
          // beyond delta by more than the sweep's motion) would otherwise fall back, once its
          // epoch leaves the ring, to its key since the element's own reference, charged with
          // all the element's motion since then (up to delta).
          if (sp.epoch - q.epoch >= kEpochs / 2) {
            q.ke = std::max(lk, q.k - entry_motion(sp, q)) - margin;
            q.epoch = sp.epoch;
          }
          // The sweep computes the pair's bounds where its pushes have put the elements
          // when it comes to it, and tightens the keys from them.
          if (lk <= need_c) near_c_.push_back({ea, eb, lk, si, qi});
          continue;
        }
        if (lk >= floor && lk > pm) continue;
        ++solid_looked_;
        const double lb = lower_bound(x, ea, eb, std::max(floor, pm));
        measured(sp, q, lb, mo);
        if (lb >= floor && lb > pm) continue;
        near_s_.push_back({ea, eb});
      }
    }
    // Two solid bodies' candidates in contact_sweep(), straight from their lists, when
    // that is element order: no other candidates, and no two of these lists share their
    // first body (each list is sorted by A's element, then B's, and A grows along solid_);
    // else into near_c_ here.
    bool direct = near_c_.empty();
    for (size_t k = 1; k < direct_.size() && direct; ++k) direct = solid_[direct_[k]].A != solid_[direct_[k - 1]].A;
    if (!direct) {
      for (const uint32_t si : direct_) contact_candidates(solid_[si], si, delta + max_motion());
      direct_.clear();
    }
    // Element order (Gauss-Seidel order matters for stacked links): each list is sorted,
    // and the lists come in body order, so this sorts only when a body has two partners.
    auto before = [](const Near& p, const Near& q) { return p.a != q.a ? p.a < q.a : p.b < q.b; };
    if (!std::is_sorted(near_c_.begin(), near_c_.end(), before)) std::sort(near_c_.begin(), near_c_.end(), before);
  }
  // What key_bound() reads of a rigid G's list, copied out once per query: a loop that
  // also stores (into near_c_, or an entry's keys) could alias sp's and the element
  // arrays' members, so reading them there would reload them for every entry (the same
  // values either way, so the same bits).
  struct KeyView {
    uint64_t gen;
    uint32_t epoch;
    double margin, dm;
    dmat4 dM;
    dvec4 dt;
    SolidPair::Memo* mep;
    SolidPair::Memo* mref;
    const dvec4* ec;   // G's element centroids
    const double* er;  // and radii
    const SolidPair* sp;  // its ring of epochs
  };
  KeyView key_view(SolidPair& sp) const {
    const uint32_t eg = bodies[sp.G].e0;
    return {sp.mgen, sp.epoch, sp.margin, sp.dm, sp.dM, sp.dt, sp.mep.data(), sp.mref.data(),
            elem_c_.data() + eg, elem_rho_.data() + eg, &sp};
  }
  // entry_bound() of a rigid G's entry, written out for the queries' thousands of entries
  // (the memos by the entry's near element, the epoch key first): the same value.
  [[gnu::always_inline]] static double key_bound(const KeyView& k, const KeptPairs::Entry& q, double need) {
    double le, mo;
    return key_bound(k, q, need, le, mo);
  }
  // The same, with its parts: le, the key since the entry's epoch (-infinity when that is
  // not remembered), and mo, entry_motion() (when the bound needed it, else NaN).
  [[gnu::always_inline]] static double key_bound(const KeyView& k, const KeptPairs::Entry& q, double need, double& le,
                                                 double& mo) {
    double l = -std::numeric_limits<double>::infinity();
    le = l;
    mo = NAN;
    if (k.epoch - q.epoch < kEpochs) {  // recent(): the key since the entry's epoch
      const uint32_t slot = q.epoch % kEpochs;
      SolidPair::Memo& mm = k.mep[q.jn * kEpochs + slot];
      if (mm.gen != k.gen) {
        mm.gen = k.gen;
        mm.v = KeptPairs::element_motion(k.sp->ring_dM[slot], k.sp->ring_dt[slot], k.sp->ring_f[slot], k.ec[q.j],
                                         k.er[q.j]) +
               k.margin;
      }
      le = l = q.ke - mm.v;
      if (l > need) return l;
    }
    SolidPair::Memo& mr = k.mref[q.jn];  // entry_motion(): the key since the reference
    if (mr.gen != k.gen) {
      mr.gen = k.gen;
      mr.v = KeptPairs::element_motion(k.dM, k.dt, k.dm, k.ec[q.j], k.er[q.j]) + k.margin;
    }
    mo = mr.v;
    return std::max(l, q.k - mr.v);
  }
  // The contact sweep's candidates of two solid bodies' list: the active entries whose
  // key bound is at most need.
  std::vector<uint32_t> direct_;  // near_pairs(false): the lists contact_sweep() takes directly
  void contact_candidates(SolidPair& sp, uint32_t si, double need) {
    const KeptPairs::Entry* list = sp.list.entries().data();
    const uint32_t eh = bodies[sp.H].e0, eg = bodies[sp.G].e0;
    const KeyView kv = key_view(sp);
    const bool swap = sp.swap;
    const uint32_t* const act = sp.active.data();
    for (size_t a = 0, na = sp.active.size(); a < na; ++a) {
      const uint32_t qi = act[a];
      const KeptPairs::Entry& q = list[qi];
      const double lk = key_bound(kv, q, need);
      if (lk <= need)
        near_c_.push_back(swap ? Near{eg + q.j, eh + q.i, lk, si, qi} : Near{eh + q.i, eg + q.j, lk, si, qi});
    }
  }
  uint32_t tig_e_ = NONE, tig_sp_ = NONE;  // tighten()'s memo of a deformable element's motions
  uint64_t tig_p_ = UINT64_MAX;
  double tig_m_ = 0, tig_pm_ = 0;
  // Tightens the keys of the kept pair behind near_c_[n] from a lower bound l of the
  // elements' distance where this sweep has put them (cur()), ma and mb their
  // moved_in_sweep(): at the query's positions the rigid sides were at most that far
  // from there; a deformable side's motion bound is taken again at its present positions
  // (pushes of this sweep move its x).
  void tighten(const Near& n, double l, double ma, double mb) {
    SolidPair& sp = solid_[n.sp];
    KeptPairs::Entry& q = sp.list.entries()[n.entry];
    if (sp.D == NONE) {
      measured(sp, q, l - ma - mb, entry_motion(sp, q));
      return;
    }
    const bool a_is_d = elems[n.a].body == sp.D;
    const uint32_t ed = a_is_d ? n.a : n.b;
    const Body& d = bodies[sp.D];
    // m: the D element's motion since the reference, p: since this query (the sweep's
    // pushes); at the query's positions the distance was at least l - ms - p. Kept for the
    // element until a push moves x (its partners on the body come one after another; S's
    // pose changes only between sweeps, each of which starts a new count of pushes).
    if (ed != tig_e_ || n.sp != tig_sp_ || pushes_ != tig_p_) {
      tig_e_ = ed;
      tig_sp_ = n.sp;
      tig_p_ = pushes_;
      tig_m_ = tig_pm_ = 0;
      for (uint8_t j = 0; j < elems[ed].n; ++j) {
        const uint32_t v = elems[ed].v[j];
        const dvec4 y = in_solid(sp.S, x[v]);
        tig_m_ = std::max(tig_m_, dist4(y, sp.e_ref[3 * size_t(ed - d.e0) + j]));
        tig_pm_ = std::max(tig_pm_, dist4(y, sp.y_now[v - d.v0]));
      }
    }
    const double m = tig_m_, p = tig_pm_;
    const double ms = a_is_d ? mb : ma;
    q.k = std::max(q.k, l - ms - m - sp.margin);
    const double fresh = l - ms - p - sp.margin;
    if (!recent(sp, q) || fresh > q.ke - since_epoch(sp, q)) {
      q.ke = fresh;
      q.epoch = sp.epoch;
    }
  }

  // [SECTION] Collision avoidance at thickness delta, with Coulomb friction (6.2.1.2)

  // One side of a contact: up to three vertices of one body with weights.
  struct Side {
    uint32_t body;
    uint8_t n;
    uint32_t v[3];
    double w[3];
  };
  // A rigid vertex's cur() is kept until its body's x or changes do (the same bits).
  uint64_t ver_ = 1;
  mutable std::vector<uint64_t> cur_ver_;
  mutable std::vector<dvec4> cur_x_;
  [[gnu::always_inline]] dvec4 cur(uint32_t i) const {  // the vertex where this sweep's changes put it
    const uint32_t bi = body_of[i];
    const Body& b = bodies[bi];
    if (b.p.material != Material::Rigid) return x[i];
    if (cur_ver_[i] == b.ver) [[likely]]
      return cur_x_[i];
    return cur_update(i, b);
  }
  // cur() of element e's vertices (p[0], p[1], p[n - 1]: a segment's second repeated), with
  // one look at their body (the sweep's bounds ask for thousands of elements).
  [[gnu::always_inline]] void cur_elem(const Element& e, dvec4* p) const {
    const Body& b = bodies[e.body];
    const uint32_t v[3] = {e.v[0], e.v[1], e.v[e.n - 1]};
    if (b.p.material != Material::Rigid) {
      for (int k = 0; k < 3; ++k) p[k] = x[v[k]];
      return;
    }
    for (int k = 0; k < 3; ++k) p[k] = cur_ver_[v[k]] == b.ver ? cur_x_[v[k]] : cur_update(v[k], b);
  }
  // Where cur() of element e's n vertices is kept (no copies: the direction gap, the
  // sweep's commonest look, reads each once).
  [[gnu::always_inline]] void cur_refs(const Element& e, const dvec4** p) const {
    const Body& b = bodies[e.body];
    if (b.p.material != Material::Rigid) {
      for (uint8_t k = 0; k < e.n; ++k) p[k] = &x[e.v[k]];
      return;
    }
    for (uint8_t k = 0; k < e.n; ++k) {
      const uint32_t v = e.v[k];
      if (cur_ver_[v] != b.ver) cur_update(v, b);
      p[k] = &cur_x_[v];
    }
  }
  [[gnu::noinline]] dvec4 cur_update(uint32_t i, const Body& b) const {
    cur_ver_[i] = b.ver;
    const dvec4& p = pos(i);
    return cur_x_[i] = p + params.dt * ((b.dv + b.sv) + (b.dW + b.sW) * (p - b.c));
  }
  dvec4 point(const Side& s) const {
    dvec4 p(0);
    for (uint8_t k = 0; k < s.n; ++k) p += s.w[k] * cur(s.v[k]);
    return p;
  }
  dvec4 point0(const Side& s) const {
    dvec4 p(0);
    for (uint8_t k = 0; k < s.n; ++k) p += s.w[k] * x0[s.v[k]];
    return p;
  }
  dvec4 velocity(const Side& s, const dvec4& p) const {
    const Body& b = bodies[s.body];
    if (b.p.material == Material::Fixed) return dvec4(0);
    if (b.p.material == Material::Rigid) return b.v_c + b.dv + (b.W + b.dW) * (p - b.c);
    dvec4 u(0);
    for (uint8_t k = 0; k < s.n; ++k) u += s.w[k] * v[s.v[k]];
    return u;
  }
  double inv_mass(const Side& s, const dvec4& p, const dvec4& n) const {
    const Body& b = bodies[s.body];
    if (b.p.material == Material::Fixed) return 0;
    if (b.p.material == Material::Rigid) return rigid_inv_mass(b, p - b.c, n);
    double k = 0;
    for (uint8_t q = 0; q < s.n; ++q) k += s.w[q] * s.w[q] * inv_m[s.v[q]];
    return k;
  }
  // Applies impulse j (a vector [N s]) at p: changes velocity and, through it, position.
  // `pose_only` moves the side by the displacement the impulse would give in one step
  // without changing its velocity (the position part of the push).
  void apply(const Side& s, const dvec4& p, const dvec4& j, bool pose_only) {
    Body& b = bodies[s.body];
    const double dt = params.dt;
    if (b.p.material == Material::Fixed) return;
    if (b.p.material == Material::Rigid) {
      b.ver = ++ver_;
      const dmat4 dL = wedge(j, p - b.c);
      const dmat4 dW = b.R * omega_body_wedge(b, to_body(b, j), to_body(b, p - b.c)) * glm::transpose(b.R);
      if (pose_only) {
        b.sv += j / b.mass;
        b.sW += dW;
      } else {
        b.P += j;
        b.L += dL;
        b.dv += j / b.mass;
        b.dW += dW;
      }
      return;
    }
    ++pushes_;  // moved_in_sweep's memo
    for (uint8_t q = 0; q < s.n; ++q) {
      const dvec4 du = (s.w[q] * inv_m[s.v[q]]) * j;
      x[s.v[q]] += dt * du;
      if (!pose_only) v[s.v[q]] += du;
    }
  }

  uint32_t contacts_ = 0;
  void resolve(const Side& A, const Side& B, double delta, double mu) {
    const dvec4 pa = point(A), pb = point(B);
    dvec4 nrm = pa - pb;
    const double d = glm::length(nrm);
    if (d >= delta) return;
    if (d > 1e-9 * delta) {
      nrm /= d;
    } else {  // touching now: separate along the line through the closest points at the start
      nrm = point0(A) - point0(B);
      const double l = glm::length(nrm);
      if (!(l > 0)) return;  // the safety pass decides
      nrm /= l;
    }
    const double K = inv_mass(A, pa, nrm) + inv_mass(B, pb, nrm);
    if (!(K > 0)) return;
    ++contacts_;
    const double dt = params.dt;
    // Position: just enough to bring the pair to delta, split by inverse mass.
    const double push = (delta - d) / (K * dt);  // as an impulse spread over one step
    apply(A, pa, push * nrm, true);
    apply(B, pb, -push * nrm, true);
    // Velocity: the approaching part removed (inelastic), then Coulomb friction.
    const dvec4 rel = velocity(A, pa) - velocity(B, pb);
    const double vn = glm::dot(rel, nrm);
    double jn = push;
    if (vn < 0) {
      const double j = -vn / K;
      apply(A, pa, j * nrm, false);
      apply(B, pb, -j * nrm, false);
      jn += j;
    }
    dvec4 vt = rel - vn * nrm;
    const double lt = glm::length(vt);
    if (mu > 0 && lt > 1e-12) {
      vt /= lt;
      const double Kt = inv_mass(A, pa, vt) + inv_mass(B, pb, vt);
      if (Kt > 0) {
        const double jt = std::min(lt / Kt, mu * jn);
        apply(A, pa, -jt * vt, false);
        apply(B, pb, jt * vt, false);
      }
    }
  }

  static bool shares(const Element& e, uint32_t q) {
    for (uint8_t k = 0; k < e.n; ++k)
      if (e.v[k] == q) return true;
    return false;
  }
  static double point_box(const dvec4& p, const Box& b) {
    return glm::length(glm::max(glm::max(b.lo - p, p - b.hi), dvec4(0)));
  }

  void vertex_element(uint32_t p, uint32_t e, double delta, double mu) {
    const Element& el = elems[e];
    Side A{body_of[p], 1, {p, 0, 0}, {1, 0, 0}};
    Side B{el.body, el.n, {el.v[0], el.v[1], el.v[2]}, {0, 0, 0}};
    const dvec4 q = cur(p), a = cur(el.v[0]), b = cur(el.v[1]);
    if (el.n == 3) {
      const dvec4 c = cur(el.v[2]);
      const auto r = closest_point_triangle(&q.x, &a.x, &b.x, &c.x, 4);
      if (r.distance >= delta) return;
      for (int k = 0; k < 3; ++k) B.w[k] = r.bary[k];
    } else {
      const auto r = closest_point_segment(&q.x, &a.x, &b.x, 4);
      if (r.distance >= delta) return;
      B.w[0] = 1 - r.t;
      B.w[1] = r.t;
    }
    resolve(A, B, delta, mu);
  }
  void edge_edge(uint32_t e1, uint32_t e2, double delta, double mu) {
    const Edge& E = edges[e1];
    const Edge& F = edges[e2];
    const dvec4 p0 = cur(E.a), p1 = cur(E.b), q0 = cur(F.a), q1 = cur(F.b);
    const auto r = closest_points_segment_segment(&p0.x, &p1.x, &q0.x, &q1.x, 4);
    if (r.distance >= delta) return;
    Side A{body_of[E.a], 2, {E.a, E.b, 0}, {1 - r.s, r.s, 0}};
    Side B{body_of[F.a], 2, {F.a, F.b, 0}, {1 - r.t, r.t, 0}};
    resolve(A, B, delta, mu);
  }

  // In R^4 a segment and a triangle, or two triangles, generically come closest at points
  // interior to both (a line and a plane are skew, two planes meet in a point): no
  // vertex-element or edge-edge feature sees those. Minimise over both parameterisations
  // (normal equations, at most 4x4) and push when the minimum lies inside both.
  void interior_pair(Side SA, Side SB, double delta, double mu) {
    // interior_features() pairs a triangle or an edge with a triangle.
    if (SA.n == 3)
      interior_pair_n<3, 3>(SA, SB, delta, mu);
    else
      interior_pair_n<2, 3>(SA, SB, delta, mu);
  }
  // The same for sides of NA and NB vertices (the loops unrolled: the same operations).
  template <uint8_t NA, uint8_t NB>
  void interior_pair_n(Side SA, Side SB, double delta, double mu) {
    dvec4 d[4];
    constexpr int k = NA - 1 + NB - 1;
    const dvec4 a0 = cur(SA.v[0]), b0 = cur(SB.v[0]);
    for (uint8_t i = 1; i < NA; ++i) d[i - 1] = cur(SA.v[i]) - a0;
    for (uint8_t j = 1; j < NB; ++j) d[NA - 1 + j - 1] = b0 - cur(SB.v[j]);
    const dvec4 r0 = a0 - b0;
    double M[4][5];
    double scale = 0;
    for (int i = 0; i < k; ++i) {
      for (int j = 0; j < k; ++j) M[i][j] = glm::dot(d[i], d[j]);
      M[i][k] = -glm::dot(d[i], r0);
      scale = std::max(scale, M[i][i]);
    }
    if (!(scale > 0)) return;
    for (int c = 0; c < k; ++c) {  // Gauss-Jordan, partial pivoting
      int piv = c;
      for (int r = c + 1; r < k; ++r)
        if (std::abs(M[r][c]) > std::abs(M[piv][c])) piv = r;
      if (!(std::abs(M[piv][c]) > 1e-12 * scale)) return;  // parallel: a boundary feature is as close
      if (piv != c)
        for (int j = 0; j <= k; ++j) std::swap(M[c][j], M[piv][j]);
      for (int r = 0; r < k; ++r) {
        if (r == c) continue;
        const double f = M[r][c] / M[c][c];
        for (int j = c; j <= k; ++j) M[r][j] -= f * M[c][j];
      }
    }
    constexpr int na = NA - 1;
    SA.w[0] = 1;
    SB.w[0] = 1;
    for (int i = 0; i < k; ++i) {
      const double z = M[i][k] / M[i][i];
      Side& S = i < na ? SA : SB;
      const int q = i < na ? i + 1 : i - na + 1;
      S.w[q] = z;
      S.w[0] -= z;
    }
    for (uint8_t q = 0; q < NA; ++q)
      if (!(SA.w[q] > 0)) return;  // not interior: another feature has it
    for (uint8_t q = 0; q < NB; ++q)
      if (!(SB.w[q] > 0)) return;
    if (glm::length(point(SA) - point(SB)) >= delta) return;
    resolve(SA, SB, delta, mu);
  }
  void interior_features(uint32_t ea, uint32_t eb, double delta, double mu) {
    const Element& A = elems[ea];
    const Element& B = elems[eb];
    if (A.n < 2 || B.n < 2 || (A.n == 2 && B.n == 2)) return;  // segment pairs: edge_edge
    const Side TA{A.body, A.n, {A.v[0], A.v[1], A.n == 3 ? A.v[2] : 0}, {0, 0, 0}};
    const Side TB{B.body, B.n, {B.v[0], B.v[1], B.n == 3 ? B.v[2] : 0}, {0, 0, 0}};
    if (A.n == 3 && B.n == 3) interior_pair(TA, TB, delta, mu);
    // Each edge of one against the other's interior (the edges' owners are not needed:
    // a pushed pair is no longer closer than delta, so a repeat does nothing).
    if (B.n == 3)
      for (uint8_t i = 0; i < (A.n == 3 ? 3 : 1); ++i)
        interior_pair(Side{A.body, 2, {A.v[i], A.v[(i + 1) % A.n], 0}, {0, 0, 0}}, TB, delta, mu);
    if (A.n == 3)
      for (uint8_t j = 0; j < (B.n == 3 ? 3 : 1); ++j)
        interior_pair(Side{B.body, 2, {B.v[j], B.v[(j + 1) % B.n], 0}, {0, 0, 0}}, TA, delta, mu);
  }

  // How far element e may have moved since this sweep began: a rigid body's pending
  // change (cur()), a deformable's pushes so far.
  struct Pending {
    uint64_t ver = 0;
    dvec4 v{0};
    dmat4 WR{0.0};
    double f = 0, reach = 0;
    bool still = true;
  };
  mutable std::vector<Pending> pending_;  // per body (rigid): for moved_in_sweep()
  mutable std::vector<uint64_t> mis_ver_;  // per element (rigid): moved_in_sweep()'s memo
  mutable std::vector<double> mis_;
  // The memo's check inline (asked several times per pair of the sweep), its update not.
  const Pending& pending(uint32_t bi) const {
    const Pending& pd = pending_[bi];
    if (pd.ver == bodies[bi].ver) [[likely]]
      return pd;
    return pending_update(bi);
  }
  [[gnu::noinline]] const Pending& pending_update(uint32_t bi) const {
    const Body& b = bodies[bi];
    Pending& pd = pending_[bi];
    {
      pd.ver = b.ver;
      pd.v = params.dt * (b.dv + b.sv);
      pd.WR = params.dt * (b.dW + b.sW) * b.R;
      pd.f = frobenius(pd.WR);
      pd.still = pd.v == dvec4(0) && pd.f == 0;
      pd.reach = glm::length(pd.v) + pd.f * b.r_max;
    }
    return pd;
  }
  // How far any point of body b may have moved since this sweep began, when that is
  // cheap: a rigid body's pending change (every point within r_max of its centre), 0 for
  // a fixed one; +infinity for a deformable one (ask moved_in_sweep per element).
  double moved_in_sweep_body(uint32_t bi) const {
    const Material mt = bodies[bi].p.material;
    if (mt == Material::Fixed) return 0;
    if (mt == Material::Rigid) return pending(bi).reach;
    return std::numeric_limits<double>::infinity();
  }
  [[gnu::always_inline]] double moved_in_sweep(uint32_t e) const {
    const Body& b = bodies[elems[e].body];
    if (b.p.material == Material::Fixed) return 0;
    if (b.p.material == Material::Rigid) {
      if (mis_ver_[e] == b.ver) [[likely]]
        return mis_[e];
      return moved_in_sweep_update(e, b);
    }
    // x since this sweep's query (the cache's scan); kept for the element until a push
    // (a cloth's element has many partners on a body, one after another in the sweep).
    if (e == mis_d_e_ && pushes_ == mis_d_p_) return mis_d_v_;
    mis_d_e_ = e;
    mis_d_p_ = pushes_;
    return mis_d_v_ = cache_.moved(b.ce0 + (e - b.e0), x);
  }
  // A rigid element's bound when its memo is out of date. cur() moves a point x = c + R (o
  // + u) of the element (o its centroid in the body's frame, |u| <= rho) by dt (v + W R o +
  // W R u): at most dt (|v + W R o| + |W|_F rho), v and W the sweep's pending changes (kept
  // per body until they change). Kept per element until the body's changes do (the same
  // bits): a resting contact asks for an element with each of its many partners.
  [[gnu::noinline]] double moved_in_sweep_update(uint32_t e, const Body& b) const {
    mis_ver_[e] = b.ver;
    const Pending& pd = pending(elems[e].body);
    if (pd.still) return mis_[e] = 0;
    return mis_[e] = glm::length(pd.v + pd.WR * elem_c_[e]) + pd.f * elem_rho_[e];
  }
  // moved_in_sweep()'s memo of a deformable element: the pushes of deformable vertices so
  // far (and each sweep's start) number the states of x.
  uint64_t pushes_ = 0;
  mutable uint64_t mis_d_p_ = UINT64_MAX;
  mutable uint32_t mis_d_e_ = NONE;
  mutable double mis_d_v_ = 0;
  void contact_sweep() {
    ++pushes_;  // the cache's scan below takes this sweep's x as its reference
    const double slack = max_motion();
    if (mis_ver_.size() != elems.size()) {
      mis_ver_.assign(elems.size(), 0);
      mis_.assign(elems.size(), 0.0);
    }
    // The pair cache holds the deformable bodies' elements only: without one it has
    // nothing to give (and its scan would still copy every position).
    if (cache_bodies_) {
      pose_all();  // the cache reads x as a whole
      for (const auto& [ca, cb, lb] : cache_.contact_pairs(x0, x)) contact_pair(cache_elem_[ca], cache_elem_[cb], lb, slack);
    }
    near_pairs(false);
    // Most kept candidates lie beyond delta by more than what their bodies' pushes in this
    // sweep can have moved them (contact_pair's first test, done here on the pair's two
    // bodies without touching its elements; the bodies' motion is asked again only when
    // some body has changed since).
    const double delta = params.thickness;
    uint32_t seen_sp = NONE;
    uint64_t seen_ver = 0;
    double ma = 0, mb = 0;
    for (const Near& n : near_c_) {
      if (n.sp != seen_sp || ver_ != seen_ver) {
        seen_sp = n.sp;
        seen_ver = ver_;
        ma = moved_in_sweep_body(solid_[n.sp].A);
        mb = moved_in_sweep_body(solid_[n.sp].B);
      }
      if (n.lb - ma - mb >= delta) continue;
      contact_pair(n.a, n.b, n.lb, slack, &n);
    }
    for (const uint32_t si : direct_) contact_direct(si, slack);
    for (Body& b : bodies) {
      if (b.p.material != Material::Rigid) continue;
      if (b.dv == dvec4(0) && b.sv == dvec4(0) && b.dW == dmat4(0.0) && b.sW == dmat4(0.0)) continue;
      b.v_c += b.dv;
      b.W += b.dW;
      b.pv += b.sv;
      b.pW += b.sW;
      b.dv = b.sv = dvec4(0);
      b.dW = b.sW = dmat4(0.0);
      repose(b);
    }
  }
  // contact_candidates() and the loop above in one pass over a list (the same pairs in the
  // same order, the same tests on the same values, without near_c_ between them), with
  // contact_pair()'s commonest outcome written out: a pair shown beyond delta by the gap
  // along its last direction (its key tightened as tighten() does).
  void contact_direct(uint32_t si, double slack) {
    SolidPair& sp = solid_[si];
    const double delta = params.thickness, need = delta + max_motion();
    KeptPairs::Entry* list = sp.list.entries().data();
    const uint32_t eh = bodies[sp.H].e0, eg = bodies[sp.G].e0, A = sp.A, B = sp.B;
    const KeyView kv = key_view(sp);
    const bool swap = sp.swap;
    const uint32_t* const act = sp.active.data();
    uint64_t seen_ver = 0;
    double ma = 0, mb = 0;
    for (size_t a = 0, na = sp.active.size(); a < na; ++a) {
      const uint32_t qi = act[a];
      KeptPairs::Entry& q = list[qi];
      double le, mo;
      const double lk = key_bound(kv, q, need, le, mo);
      if (!(lk <= need)) continue;
      if (ver_ != seen_ver) {
        seen_ver = ver_;
        ma = moved_in_sweep_body(A);
        mb = moved_in_sweep_body(B);
      }
      if (lk - ma - mb >= delta) continue;
      const Near n = swap ? Near{eg + q.j, eh + q.i, lk, si, qi} : Near{eh + q.i, eg + q.j, lk, si, qi};
      const double me_a = moved_in_sweep(n.a), me_b = moved_in_sweep(n.b);
      if (lk - me_a - me_b >= delta) continue;
      if (const SolidPair::Look& lo = sp.look[qi]; !lo.pushed && lo.n != dvec4(0)) {
        if (const double lc = dir_gap_cur(n.a, n.b, lo.n); lc >= delta) {
          // measured() from the key's parts (the same memos, so the same values).
          tighten_keys(q, lc - me_a - me_b, mo, kv.margin, kv.epoch - q.epoch < kEpochs, le, kv.epoch);
          continue;
        }
      }
      contact_pair(n.a, n.b, lk, slack, &n);
    }
  }
  // One candidate pair of the sweep (lb: a lower bound of its distance at the query).
  // kept: the kept pair behind it (pairs with a rigid or fixed body), whose key the
  // bounds computed here tighten; its exact distance then skips the feature tests of a
  // pair that is not within delta (a pair kept at its resting distance is looked at
  // every sweep).
  void contact_pair(uint32_t ea, uint32_t eb, double lb, double slack, const Near* kept = nullptr) {
    {
      const double delta = pair_delta(ea, eb);
      // Farther than delta when listed, and this sweep has not moved them enough since (a
      // kept pair: contact_sweep() has tested what its bodies' pending changes allow).
      const double ma = moved_in_sweep(ea), mb = moved_in_sweep(eb);
      if (lb - ma - mb >= delta) return;
      // Where this sweep has put them. Two solid bodies: first the gap along the direction
      // that bounded the pair last (it moved little since), then the full bound.
      // dl: a kept pair's look (its direction); pl: the same for two solid bodies, whose
      // looks also remember a push.
      SolidPair::Look* dl = kept ? &solid_[kept->sp].look[kept->entry] : nullptr;
      SolidPair::Look* pl = dl && solid_[kept->sp].D == NONE ? dl : nullptr;
      if (pl && pl->pushed) {
        // Pushed at its last look, so most likely still within delta: the features straight
        // away (bounds would only delay them; a pair not within delta gets no push).
        const uint32_t before = contacts_;
        features(ea, eb, delta, slack);
        pl->pushed = contacts_ != before;
        return;
      }
      // A cloth's pair with a body it lies on keeps the direction of its last bound as
      // well: the gap along it comes first (the cloth slides a millimetre or so a step over
      // the body, and the gap along the old direction follows it).
      double lc = -std::numeric_limits<double>::infinity();
      if (dl && dl->n != dvec4(0)) lc = dir_gap_cur(ea, eb, dl->n);
      if (!(lc >= delta)) {
        dvec4 n(0);
        const double lf = lower_bound_cur(ea, eb, delta, dl ? &n : nullptr);
        if (!(lc >= lf)) {
          lc = lf;
          if (dl && n != dvec4(0)) dl->n = n;
        }
      }
      if (kept) tighten(*kept, lc, ma, mb);
      if (lc >= delta) return;
      // Two solid bodies: most such pairs rest near delta without being within it (links
      // on links), so their exact distance spares the feature tests; when it is beyond
      // delta, the direction between the closest points that alternating projections
      // reach is kept for the next look (its gap is then close to the distance). So do a
      // cloth's pairs with a body it lies on: their lower bound is below delta over a
      // facet's neighbours (their planes pass under the cloth), most are not within it (a
      // few dozen of some thousand pushed a sweep), and the exact distance tightens the
      // key, so that the next sweeps and steps skip the pair while its motion leaves it
      // beyond delta. A deformable body's own pairs within this are mostly in contact: the
      // features straight away.
      if (pl) {
        ++solid_exact_;
        const double dc = distance_cur(ea, eb);
        tighten(*kept, dc, ma, mb);
        if (dc >= delta) {
          const dvec4 n = separating_dir_cur(ea, eb);
          if (n != dvec4(0) && dir_gap_cur(ea, eb, n) > lc) pl->n = n;
          return;
        }
        const uint32_t before = contacts_;
        features(ea, eb, delta, slack);
        pl->pushed = contacts_ != before;
        return;
      }
      if (kept) {
        ++solid_exact_;
        // Exact below 2 delta (the sweeps look at pairs within 1.5 delta), else a lower bound
        // of at least that: the decision is the same, and the key as good for the sweeps.
        // A pair beyond delta keeps the direction between its closest points: the cloth
        // slides along the body, which the key charges in full, while the gap along that
        // direction drops only by the motion across it (the pairs over a facet's neighbours,
        // whose lower bound fell short, are then shown beyond delta at the next look).
        dvec4 n(0);
        const double dc = distance_cur(ea, eb, 2 * delta, &n);
        tighten(*kept, dc, ma, mb);
        if (dc >= delta) {
          if (n != dvec4(0)) dl->n = n;
          return;
        }
      }
      features(ea, eb, delta, slack);
    }
  }
  // The feature tests of a pair (vertex-element, interior pairs, edge-edge), each pushing
  // what is closer than delta.
  void features(uint32_t ea, uint32_t eb, double delta, double slack) {
    const Element& A = elems[ea];
    const Element& B = elems[eb];
    const double mu = 0.5 * (bodies[A.body].p.friction + bodies[B.body].p.friction);
    const Box ba = elem_box_pos(ea), bb = elem_box_pos(eb);
    if (box_distance(ba, bb) > delta + slack) return;
    for (uint8_t k = 0; k < A.n; ++k)
      if (owner_of[A.v[k]] == ea && !shares(B, A.v[k]) && point_box(pos(A.v[k]), bb) < delta + slack)
        vertex_element(A.v[k], eb, delta, mu);
    for (uint8_t k = 0; k < B.n; ++k)
      if (owner_of[B.v[k]] == eb && !shares(A, B.v[k]) && point_box(pos(B.v[k]), ba) < delta + slack)
        vertex_element(B.v[k], ea, delta, mu);
    if (!adjacent(ea, eb)) interior_features(ea, eb, delta, mu);
    const uint8_t na = A.n == 3 ? 3 : 1, nb = B.n == 3 ? 3 : 1;
    for (uint8_t i = 0; i < na; ++i) {
      const uint32_t e1 = A.edge[i];
      if (edges[e1].owner != ea) continue;
      for (uint8_t j = 0; j < nb; ++j) {
        const uint32_t e2 = B.edge[j];
        if (edges[e2].owner != eb) continue;
        const Edge& E = edges[e1];
        const Edge& F = edges[e2];
        if (E.a == F.a || E.a == F.b || E.b == F.a || E.b == F.b) continue;
        Box be, bf;
        be.add(pos(E.a));
        be.add(pos(E.b));
        bf.add(pos(F.a));
        bf.add(pos(F.b));
        if (box_distance(be, bf) < delta + slack) edge_edge(e1, e2, delta, mu);
      }
    }
  }

  // [SECTION] The safety pass: no passage, by construction
  //
  // Between steps every vertex moves on the segment x0 -> x1, so every point of an
  // element moves no faster than its fastest vertex, and the distance d(t) between two
  // elements is Lipschitz with constant m = (largest motion in a) + (largest in b). From
  // d(t) >= d0 - m t and d(t) >= d1 - m (1 - t): d(t) >= (d0 + d1 - m) / 2 on the whole
  // step. A pair is certified when that bound is positive and it ends no closer than
  // min(floor, d0), floor = delta / 4; box distances are lower bounds of d0 and d1 and
  // certify most pairs without the exact distance. A pair that fails has the motion of
  // all its movable vertices undone (a rigid body: the whole body), which only shrinks
  // motions, so the candidate pairs stay valid; repeat until nothing fails. Undoing
  // everything gives back the previous, valid state, so the loop ends.

  // A vertex's motion this step, |x - x0| (a revert sets x = x0: 0 then), and each
  // body's largest: a deformable body's taken over its vertices, a rigid body's first
  // bounded by KeptPairs::pose_motion(), and taken over its vertices only when a pair
  // needs it (body_motion_exact(): near_pairs(true)).
  double vertex_motion(uint32_t i) const { return glm::length(x[i] - x0[i]); }
  std::vector<uint8_t> body_motion_taken_;  // body_motion_ is the largest vertex motion
  void take_body_motion() {
    const uint32_t nb = uint32_t(bodies.size());
    body_motion_.assign(nb, 0.0);
    body_motion_taken_.assign(nb, 0);
    for (uint32_t bi = 0; bi < nb; ++bi) {
      const Body& b = bodies[bi];
      if (b.p.material == Material::Rigid) {
        body_motion_[bi] = KeptPairs::pose_motion(b.c0, b.R0, b.c, b.R, b.r_max);
        continue;
      }
      body_motion_exact(bi);
    }
    body_motion_stale_ = false;
  }
  void body_motion_exact(uint32_t bi) {
    if (body_motion_taken_[bi]) return;
    body_motion_taken_[bi] = 1;
    double m = 0;
    for (uint32_t i = bodies[bi].v0; i < bodies[bi].v0 + bodies[bi].vn; ++i) m = std::max(m, vertex_motion(i));
    body_motion_[bi] = m;
  }
  double elem_motion(uint32_t e) const {
    double q = 0;
    for (uint8_t k = 0; k < elems[e].n; ++k) q = std::max(q, vertex_motion(elems[e].v[k]));
    return q;
  }
  double elem_distance(const std::vector<dvec4>& pos, uint32_t ea, uint32_t eb) const {
    const Element& A = elems[ea];
    const Element& B = elems[eb];
    const double *a0 = &pos[A.v[0]].x, *a1 = &pos[A.v[1]].x, *b0 = &pos[B.v[0]].x, *b1 = &pos[B.v[1]].x;
    if (A.n == 3 && B.n == 3) return triangle_triangle_distance(a0, a1, &pos[A.v[2]].x, b0, b1, &pos[B.v[2]].x, 4);
    if (A.n == 2 && B.n == 3) return segment_triangle_distance(a0, a1, b0, b1, &pos[B.v[2]].x, 4);
    if (A.n == 3 && B.n == 2) return segment_triangle_distance(b0, b1, a0, a1, &pos[A.v[2]].x, 4);
    return closest_points_segment_segment(a0, a1, b0, b1, 4).distance;
  }
  bool adjacent(uint32_t ea, uint32_t eb) const {
    const Element& A = elems[ea];
    for (uint8_t k = 0; k < A.n; ++k)
      if (shares(elems[eb], A.v[k])) return true;
    return false;
  }
  // Undoes this step's motion of element e's movable vertices; false if nothing moved.
  bool revert(uint32_t e) {
    bool any = false;
    for (uint8_t k = 0; k < elems[e].n; ++k) {
      const uint32_t i = elems[e].v[k];
      const uint32_t bi = body_of[i];
      Body& b = bodies[bi];
      if (b.p.material == Material::Fixed) continue;
      if (b.p.material == Material::Rigid) {
        if (b.reverted) continue;
        b.reverted = true;
        b.ver = ++ver_;
        b.c = b.c0;
        b.R = b.R0;
        b.P = dvec4(0);
        b.L = dmat4(0.0);
        for (uint32_t q = b.v0; q < b.v0 + b.vn; ++q) x[q] = x0[q];
        body_motion_stale_ = true;
        stats.clamped += b.vn;
        any = true;
        continue;
      }
      if (reverted[i]) continue;
      reverted[i] = 1;
      x[i] = x0[i];
      v[i] = dvec4(0);
      body_motion_stale_ = true;
      ++stats.clamped;
      any = true;
    }
    return any;
  }
  // A lower bound of the elements' distance: the larger of the boxes' gap and the gap of
  // the balls about their centroids (the boxes of neighbours in a flat cloth touch).
  // need: the caller's threshold (the costlier bound only below it).
  double lower_bound(const std::vector<dvec4>& pos, uint32_t ea, uint32_t eb,
                     double need = std::numeric_limits<double>::infinity()) const {
    const Element& A = elems[ea];
    const Element& B = elems[eb];
    const dvec4 pa[3] = {pos[A.v[0]], pos[A.v[1]], pos[A.v[A.n - 1]]};
    const dvec4 pb[3] = {pos[B.v[0]], pos[B.v[1]], pos[B.v[B.n - 1]]};
    return lower_bound_pts(pa, A.n, pb, B.n, need);
  }
  // What lower_bound_pts needs of one element: its centroid and box, and (a triangle's,
  // taken when first needed) an orthonormal basis of its plane's directions.
  struct Prep {
    dvec4 c{0};
    Box box;
    dvec4 u1{0}, u2{0};
    double l1 = 0, t2x = 0, l2 = 0;  // the triangle in u1, u2: (0, 0), (l1, 0), (t2x, l2)
    double enx[3] = {0, 0, 0}, eny[3] = {0, 0, 0};  // its edges' outward unit normals there
    uint8_t edges = 0;                              // bit e: edge e has a length
    int8_t plane = -1;  // -1: not taken yet, 0: a sliver (no plane gap), 1: u1, u2
  };
  // lower_bound(x, ...) with each element's Prep kept while its body is where it was (a
  // rigid body's ver, a fixed body's never changes; a deformable one's is taken afresh):
  // the same operations on the same values, so the same bits, and a rebuild's element
  // with its dozen or so partners prepares once.
  mutable std::vector<Prep> prep_;
  mutable std::vector<uint64_t> prep_ver_;
  Prep& prep_at(uint32_t e, const dvec4* p, Prep& scratch) const {
    const Body& b = bodies[elems[e].body];
    if (deformable(elems[e].body)) {
      prep_pts(p, elems[e].n, scratch);
      return scratch;
    }
    if (prep_.size() != elems.size()) {
      prep_.assign(elems.size(), Prep{});
      prep_ver_.assign(elems.size(), 0);
    }
    if (prep_ver_[e] != b.ver) {
      prep_ver_[e] = b.ver;
      prep_pts(p, elems[e].n, prep_[e]);
    }
    return prep_[e];
  }
  [[gnu::always_inline]] double lower_bound_x(uint32_t ea, uint32_t eb, double need) const {
    const Element& A = elems[ea];
    const Element& B = elems[eb];
    const dvec4 pa[3] = {pos(A.v[0]), pos(A.v[1]), pos(A.v[A.n - 1])};
    const dvec4 pb[3] = {pos(B.v[0]), pos(B.v[1]), pos(B.v[B.n - 1])};
    return lower_bound_prep(pa, A.n, prep_at(ea, pa, scratch_a_), pb, B.n, prep_at(eb, pb, scratch_b_), need);
  }
  // lower_bound_x()'s Preps of deformable elements (members: a rebuild asks for thousands
  // of bounds, and a Prep on the stack would be initialised for each).
  mutable Prep scratch_a_, scratch_b_;
  // The exact distance of two elements at cur(); with a finite cap, two triangles' only
  // when it is below cap (else a lower bound of at least cap).
  // dir: if given (two triangles, a finite cap), the unit direction from a's closest point
  // to b's, or zero (triangle_triangle_distance_below).
  double distance_cur(uint32_t ea, uint32_t eb, double cap = std::numeric_limits<double>::infinity(),
                      dvec4* dir = nullptr) const {
    const Element& A = elems[ea];
    const Element& B = elems[eb];
    dvec4 pa[3], pb[3];
    cur_elem(A, pa);
    cur_elem(B, pb);
    if (A.n == 3 && B.n == 3 && cap < std::numeric_limits<double>::infinity())
      return triangle_triangle_distance_below(&pa[0].x, &pa[1].x, &pa[2].x, &pb[0].x, &pb[1].x, &pb[2].x, cap, 4,
                                              dir ? &dir->x : nullptr);
    if (dir) *dir = dvec4(0);
    return distance_pts(pa, A.n, pb, B.n);
  }
  static double distance_pts(const dvec4* pa, uint8_t na, const dvec4* pb, uint8_t nb) {
    if (na == 3 && nb == 3) return triangle_triangle_distance(&pa[0].x, &pa[1].x, &pa[2].x, &pb[0].x, &pb[1].x, &pb[2].x, 4);
    if (na == 2 && nb == 3) return segment_triangle_distance(&pa[0].x, &pa[1].x, &pb[0].x, &pb[1].x, &pb[2].x, 4);
    if (na == 3 && nb == 2) return segment_triangle_distance(&pb[0].x, &pb[1].x, &pa[0].x, &pa[1].x, &pa[2].x, 4);
    return closest_points_segment_segment(&pa[0].x, &pa[1].x, &pb[0].x, &pb[1].x, 4).distance;
  }
  double lower_bound_cur(uint32_t ea, uint32_t eb, double need, dvec4* dir = nullptr) const {
    const Element& A = elems[ea];
    const Element& B = elems[eb];
    dvec4 pa[3], pb[3];
    cur_elem(A, pa);
    cur_elem(B, pb);
    return lower_bound_pts(pa, A.n, pb, B.n, need, dir);
  }
  // The gap of the elements' projections on the unit direction n (from a towards b) at
  // their cur() positions: a lower bound of their distance for any unit n, since a
  // projection is 1-Lipschitz and each element projects into its vertices' interval.
  [[gnu::always_inline]] double dir_gap_cur(uint32_t ea, uint32_t eb, const dvec4& n) const {
    const Element& A = elems[ea];
    const Element& B = elems[eb];
    // The sweep's commonest case, written out: two rigid triangles (the same operations on
    // the same values as the general loop below).
    const Body& ba = bodies[A.body];
    const Body& bb = bodies[B.body];
    if (A.n == 3 && B.n == 3 && ba.p.material == Material::Rigid && bb.p.material == Material::Rigid) {
      for (int k = 0; k < 3; ++k) {
        if (cur_ver_[A.v[k]] != ba.ver) [[unlikely]]
          cur_update(A.v[k], ba);
        if (cur_ver_[B.v[k]] != bb.ver) [[unlikely]]
          cur_update(B.v[k], bb);
      }
      const dvec4* cx = cur_x_.data();
      const dvec4 o = cx[A.v[0]];
      const double hi = std::max(std::max(0.0, glm::dot(n, cx[A.v[1]] - o)), glm::dot(n, cx[A.v[2]] - o));
      const double lo = std::min(std::min(std::min(std::numeric_limits<double>::infinity(), glm::dot(n, cx[B.v[0]] - o)),
                                          glm::dot(n, cx[B.v[1]] - o)),
                                 glm::dot(n, cx[B.v[2]] - o));
      return lo - hi;
    }
    const dvec4 *pa[3], *pb[3];
    cur_refs(A, pa);
    cur_refs(B, pb);
    const dvec4 o = *pa[0];
    double hi = 0, lo = std::numeric_limits<double>::infinity();
    for (uint8_t k = 1; k < A.n; ++k) hi = std::max(hi, glm::dot(n, *pa[k] - o));
    for (uint8_t k = 0; k < B.n; ++k) lo = std::min(lo, glm::dot(n, *pb[k] - o));
    return lo - hi;
  }
  // A direction from element a towards b close to the one between their closest points
  // at cur(): three rounds of alternating closest points (from a's centroid), or zero.
  dvec4 separating_dir_cur(uint32_t ea, uint32_t eb) const {
    const Element& A = elems[ea];
    const Element& B = elems[eb];
    dvec4 pa[3], pb[3];
    cur_elem(A, pa);
    cur_elem(B, pb);
    auto closest = [](const dvec4* t, uint8_t n, const dvec4& p) {
      if (n == 3) {
        const auto r = closest_point_triangle(&p.x, &t[0].x, &t[1].x, &t[2].x, 4);
        return r.bary[0] * t[0] + r.bary[1] * t[1] + r.bary[2] * t[2];
      }
      const auto r = closest_point_segment(&p.x, &t[0].x, &t[1].x, 4);
      return (1 - r.t) * t[0] + r.t * t[1];
    };
    dvec4 p = (pa[0] + pa[1] + pa[2]) / 3.0, q = p;
    if (A.n == 2) p = 0.5 * (pa[0] + pa[1]);
    for (int k = 0; k < 3; ++k) {
      q = closest(pb, B.n, p);
      p = closest(pa, A.n, q);
    }
    const double l = dist4(p, q);
    return l > 0 && std::isfinite(l) ? (q - p) / l : dvec4(0);
  }
  static void prep_pts(const dvec4* p, uint8_t n, Prep& s) {
    s.c = dvec4(0);
    s.box = Box{};
    for (uint8_t k = 0; k < n; ++k) {
      s.c += p[k];
      s.box.add(p[k]);
    }
    s.c /= double(n);
    s.plane = -1;
  }
  static bool prep_plane(const dvec4* t, Prep& s) {
    if (s.plane < 0) {
      s.plane = 0;
      dvec4 u1 = t[1] - t[0], u2 = t[2] - t[0];
      const double l1 = glm::length(u1);
      if (!(l1 > 0)) return false;
      u1 /= l1;
      const double t2x = glm::dot(u2, u1);
      u2 -= t2x * u1;
      const double l2 = glm::length(u2);
      if (!(l2 > 1e-3 * l1)) return false;
      s.u1 = u1;
      s.u2 = u2 / l2;
      s.l1 = l1, s.t2x = t2x, s.l2 = l2;
      s.plane = 1;
      const double px[3] = {0, l1, t2x}, py[3] = {0, 0, l2};  // counterclockwise (l2 > 0)
      s.edges = 0;
      for (int e = 0; e < 3; ++e) {
        const int f = (e + 1) % 3;
        const double ex = px[f] - px[e], ey = py[f] - py[e], el = std::sqrt(ex * ex + ey * ey);
        if (!(el > 0)) continue;
        s.enx[e] = ey / el, s.eny[e] = -ex / el;  // outward for a counterclockwise triangle
        s.edges |= uint8_t(1 << e);
      }
    }
    return s.plane == 1;
  }
  // A lower bound of the distance from the hull of q[0..nq) to triangle t: g, the distance
  // to t's affine plane (in the plane's normal space, the projected hull against the
  // origin), with s, how far the hull's shadow in the plane lies beyond one of t's edges
  // (along that edge's outward normal n in the plane): for a point p = y + v of the hull (y
  // in the plane, v normal to it) and a point z of t, |p - z|^2 = |y - z|^2 + |v|^2 >=
  // (n.(y - z))^2 + |v|^2 >= s^2 + g^2 (n.z is at most the edge's n.a on t). So sqrt(g^2 +
  // s^2): close to the distance for elements lying along each other, and for an element
  // over a neighbouring facet (a cloth lying on a body), whose closest points are on the
  // facet's edge. 0 for a sliver, whose normal space rounding would blur.
  static double plane_gap(const dvec4* t, Prep& ts, const dvec4* q, uint8_t nq, dvec4* dir = nullptr) {
    return nq == 3 ? plane_gap_n<3>(t, ts, q, dir) : plane_gap_n<2>(t, ts, q, dir);
  }
  // The same for a hull of NQ points (the loops unrolled: the same operations).
  template <uint8_t NQ>
  static double plane_gap_n(const dvec4* t, Prep& ts, const dvec4* q, dvec4* dir) {
    constexpr uint8_t nq = NQ;
    if (!prep_plane(t, ts)) return 0;
    const dvec4 u1 = ts.u1, u2 = ts.u2;
    dvec4 r[3];
    double qx[3], qy[3];
    for (uint8_t k = 0; k < nq; ++k) {
      const dvec4 d = q[k] - t[0];
      qx[k] = glm::dot(d, u1);
      qy[k] = glm::dot(d, u2);
      r[k] = d - qx[k] * u1 - qy[k] * u2;
    }
    dvec4 z;
    if constexpr (NQ == 3)
      z = origin_triangle(r[0], r[1], r[2]);
    else
      z = origin_segment(r[0], r[1]);
    // g certified whatever z is: the hull's points project on z's direction u no nearer
    // than its vertices' least projection, so min(|z|, that) is a lower bound of its
    // distance to the origin (|z| itself when z is the closest point). For a nearly
    // degenerate projected triangle the region tests are decided by rounding and z can lie
    // far from the closest point: a 3D scene's triangle projects into another's normal
    // space (its 3D normal and w) onto one line.
    double g = glm::length(z);
    if (g > 0) {
      const dvec4 u = z / g;
      double m = std::numeric_limits<double>::infinity();
      for (uint8_t k = 0; k < nq; ++k) m = std::min(m, glm::dot(u, r[k]));
      g = std::max(0.0, std::min(g, m));
      z = g * u;
    }
    const double px[3] = {0, ts.l1, ts.t2x}, py[3] = {0, 0, ts.l2};
    double s = 0, sx = 0, sy = 0;
    for (int e = 0; e < 3; ++e) {
      if (!(ts.edges & (1 << e))) continue;
      const double nx = ts.enx[e], ny = ts.eny[e];  // prep_plane()'s edge normals
      double m = std::numeric_limits<double>::infinity();
      for (uint8_t k = 0; k < nq; ++k) m = std::min(m, nx * (qx[k] - px[e]) + ny * (qy[k] - py[e]));
      if (m > s) s = m, sx = nx, sy = ny;
    }
    const double lb = std::sqrt(g * g + s * s);
    // The direction d = (z + s n) / lb: every point p of the (convex) hull has z.v >= g^2
    // (z = g u, and u.v >= g over the projected hull) and n.(p - w) >= s for every
    // point w of t, which has z.w = 0 (z lies in the plane's normal space), so the gap along
    // d is at least (g^2 + s^2) / lb = lb.
    if (dir && lb > 0) *dir = (z + s * (sx * u1 + sy * u2)) / lb;
    return lb;
  }
  // The closest points to the origin of a segment and of a triangle (the Voronoi regions
  // of the triangle's features, dot products only: any dimension).
  static dvec4 origin_segment(const dvec4& a, const dvec4& b) {
    const dvec4 ab = b - a;
    const double l = glm::dot(ab, ab);
    const double t = l > 0 ? std::clamp(-glm::dot(a, ab) / l, 0.0, 1.0) : 0.0;
    return a + t * ab;
  }
  static dvec4 origin_triangle(const dvec4& a, const dvec4& b, const dvec4& c) {
    const dvec4 ab = b - a, ac = c - a, ap = -a;
    const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return a;
    const dvec4 bp = -b;
    const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return b;
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + (d1 / (d1 - d3)) * ab;
    const dvec4 cp = -c;
    const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return c;
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + (d2 / (d2 - d6)) * ac;
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
      return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
    const double den = va + vb + vc;
    if (!(std::abs(den) > 0)) {
      const dvec4 z[3] = {origin_segment(a, b), origin_segment(b, c), origin_segment(a, c)};
      int k = 0;
      for (int q = 1; q < 3; ++q)
        if (glm::length(z[q]) < glm::length(z[k])) k = q;
      return z[k];
    }
    return a + (vb / den) * ab + (vc / den) * ac;
  }
  // dir: if given, the unit direction (from a towards b) along which the elements'
  // projections are as far apart as the bound returned, when that is positive (each
  // part of the bound is such a gap: the box gap along its signed axis gaps, the centroid
  // line's, each plane gap along the closest point of the other hull's projection).
  static double lower_bound_pts(const dvec4* pa, uint8_t na, const dvec4* pb, uint8_t nb, double need,
                                dvec4* dir = nullptr) {
    Prep sa, sb;
    prep_pts(pa, na, sa);
    prep_pts(pb, nb, sb);
    return lower_bound_prep(pa, na, sa, pb, nb, sb, need, dir);
  }
  // The same from the elements' Preps (kept per element while its body does not move).
  static double lower_bound_prep(const dvec4* pa, uint8_t na, Prep& sa, const dvec4* pb, uint8_t nb, Prep& sb,
                                 double need, dvec4* dir = nullptr) {
    if (na == 3) return nb == 3 ? lower_bound_prep_n<3, 3>(pa, sa, pb, sb, need, dir) : lower_bound_prep_n<3, 2>(pa, sa, pb, sb, need, dir);
    return nb == 3 ? lower_bound_prep_n<2, 3>(pa, sa, pb, sb, need, dir) : lower_bound_prep_n<2, 2>(pa, sa, pb, sb, need, dir);
  }
  // The same for NA and NB points (the loops unrolled: the same operations).
  template <uint8_t NA, uint8_t NB>
  static double lower_bound_prep_n(const dvec4* pa, Prep& sa, const dvec4* pb, Prep& sb, double need, dvec4* dir) {
    constexpr uint8_t na = NA, nb = NB;
    const dvec4 ca = sa.c, cb = sb.c;
    const Box &ba = sa.box, &bb = sb.box;
    // The gap of the projections on the line through the centroids (at least the gap of
    // the balls about them, and far tighter for tilted neighbours).
    const double l = dist4(ca, cb);
    double gap = 0;
    if (l > 0) {
      const dvec4 n = (cb - ca) / l;
      double hi_a = -std::numeric_limits<double>::infinity(), lo_b = std::numeric_limits<double>::infinity();
      for (uint8_t k = 0; k < na; ++k) hi_a = std::max(hi_a, glm::dot(n, pa[k] - ca));
      for (uint8_t k = 0; k < nb; ++k) lo_b = std::min(lo_b, glm::dot(n, pb[k] - ca));
      gap = lo_b - hi_a;
    }
    const double bd = box_distance(ba, bb);
    double lb = std::max(bd, gap);
    if (dir) {
      if (gap >= bd && gap > 0) {
        *dir = (cb - ca) / l;
      } else if (bd > 0) {
        const dvec4 up = glm::max(bb.lo - ba.hi, dvec4(0)), down = glm::max(ba.lo - bb.hi, dvec4(0));
        *dir = (up - down) / glm::length(up - down);
      }
    }
    // Elements lying along each other (cloth on a body, a link on a link): each one's
    // distance to the other's plane is close to their distance.
    // sign: +1 when t is a's triangle (the gap's direction points from t to the other).
    auto take = [&](double g, const dvec4& n, double sign) {
      if (g > lb) {
        lb = g;
        if (dir) *dir = sign * n;
      }
    };
    dvec4 n;
    if constexpr (NA == 3)
      if (lb < need) take(plane_gap_n<NB>(pa, sa, pb, dir ? &n : nullptr), n, 1.0);
    if constexpr (NB == 3)
      if (lb < need) take(plane_gap_n<NA>(pb, sb, pa, dir ? &n : nullptr), n, -1.0);
    return lb;
  }
  void safety_pass() {
    take_body_motion();  // each body's largest vertex motion, or a bound of it
    // The cache certifies most pairs from their budgets; the rest are tested here. A revert
    // can carry a vertex out of the cache's skin: then it rebuilds and the pass runs again.
    for (bool again = true; again || (cache_bodies_ && !cache_.covers());) {
      again = false;
      auto check = [&](uint32_t ea, uint32_t eb) {
        if (elems[ea].body == elems[eb].body && adjacent(ea, eb)) return;
        const double floor = 0.25 * pair_delta(ea, eb);
        const double mo = elem_motion(ea) + elem_motion(eb);
        const double lb1 = lower_bound(x, ea, eb);
        const double lb0 = lower_bound(x0, ea, eb);
        if (lb1 >= floor && lb0 + lb1 - mo > 0) return;
        ++stats.safety_exact;
        const double d1 = elem_distance(x, ea, eb);
        const double d0 = elem_distance(x0, ea, eb);
        if (d1 >= std::min(floor, d0) && d0 + d1 - mo > 0) return;
        const bool ra = revert(ea), rb = revert(eb);
        again = again || ra || rb;
      };
      if (cache_bodies_)
        for (const auto& [ca, cb] : cache_.uncertified(x0, x)) check(cache_elem_[ca], cache_elem_[cb]);
      near_pairs(true);  // every pair with a rigid or fixed body not certified at this x
      for (const auto& [ea, eb] : near_s_) check(ea, eb);
    }
  }

  void step() {
    const auto t0 = std::chrono::steady_clock::now();
    stats.contacts = 0;
    stats.clamped = 0;
    contacts_ = 0;
    // x0 = x, by a swap: a rigid body's x then holds an older pose, which pose() marks
    // out of date (pos() and pose_all() fill it in from c and R, as integrate() moves them).
    std::swap(x0, x);
    for (Body& b : bodies) {
      if (b.p.material == Material::Rigid)
        pose(b);
      else
        std::copy(x0.begin() + b.v0, x0.begin() + b.v0 + b.vn, x.begin() + b.v0);
    }
    std::fill(touched.begin(), touched.end(), uint8_t(0));
    std::fill(reverted.begin(), reverted.end(), uint8_t(0));
    for (Body& b : bodies) b.reverted = false;
    integrate();
    provot_and_clamp();
    for (int sweep_i = 0; sweep_i < 3; ++sweep_i) {
      const uint32_t before = contacts_;
      contact_sweep();
      if (contacts_ == before) break;
      if (sweep_i == 0) stats.contacts = contacts_;
    }
    if (stats.contacts == 0) stats.contacts = contacts_;
    limit_rigid_reach();
    pose_all();
    safety_pass();
    if (stats.clamped)  // else no vertex was reverted
      for (uint32_t i = 0; i < x.size(); ++i)
        if (reverted[i]) v[i] = dvec4(0);
    cache_.commit();
    for (Body& b : bodies) std::copy(x.begin() + b.v0, x.begin() + b.v0 + b.vn, b.out.begin());
    ++stats.steps;
    const PairCache::Counters& pc = cache_.counters();
    stats.pairs_visited = pc.visited;
    stats.pairs_tightened = pc.tightened;
    stats.pairs_candidates = pc.candidates;
    stats.pairs_uncertified = pc.uncertified;
    stats.list_rebuilds = cache_.rebuilds();
    stats.solid_rebuilds = solid_rebuilds_;
    stats.solid_relists = solid_relists_;
    stats.solid_relisted = solid_relisted_;
    stats.solid_exact = solid_exact_;
    stats.solid_looked = solid_looked_;
    stats.last_step_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  Energy energy() const {
    Energy e;
    for (uint32_t bi = 0; bi < bodies.size(); ++bi) {
      const Body& b = bodies[bi];
      if (b.p.material == Material::Fixed) continue;
      if (b.p.material == Material::Rigid) {
        e.kinetic += rigid_kinetic(b);
        e.gravity -= b.mass * glm::dot(params.gravity, b.c);
        continue;
      }
      for (uint32_t i = b.v0; i < b.v0 + b.vn; ++i) {
        e.kinetic += 0.5 * m[i] * glm::dot(v[i], v[i]);
        e.gravity -= m[i] * glm::dot(params.gravity, x[i]);
      }
      for (uint32_t s = b.s0; s < b.s0 + b.sn; ++s) {
        const double l = dist4(x[springs[s].a], x[springs[s].b]) - springs[s].rest;
        e.elastic += 0.5 * springs[s].k * l * l;
      }
    }
    if (grab.on) {
      const dvec4 d = grab.target - x[bodies[grab.body].v0 + grab.vertex];
      e.elastic += 0.5 * grab.k * glm::dot(d, d);
    }
    return e;
  }
  double carry = 0;
};

// [SECTION] Queries

World::World(const WorldParams& p) : impl_(std::make_unique<Impl>()) {
  require_in("dt [s]", p.dt, Limits::min_dt, Limits::max_dt);
  if (!(p.thickness > 0)) throw std::invalid_argument("thickness must be above 0 [su]");
  require_in("thickness [su]", p.thickness, 0, Limits::max_thickness);
  if (!within4(p.gravity, Limits::max_gravity))
    throw std::invalid_argument("gravity must be finite and within " + range_text(Limits::max_gravity) + " [su/s^2]");
  impl_->params = p;
}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

size_t World::add_surface(const Surface& s, const BodyParams& p) {
  return impl_->add(s.positions, s.triangles, false, false, &s, p);
}
size_t World::add_curve(const Curve& c, const BodyParams& p) {
  return impl_->add(c.positions, {}, true, c.closed, nullptr, p);
}
size_t World::body_count() const { return impl_->bodies.size(); }
Material World::material(size_t b) const { return impl_->bodies.at(b).p.material; }
const BodyParams& World::body_params(size_t b) const { return impl_->bodies.at(b).p; }
void World::set_velocities(size_t b, const std::vector<glm::dvec4>& vel) {
  auto& body = impl_->bodies.at(b);
  if (!impl_->deformable(uint32_t(b))) throw std::invalid_argument("set_velocities: not a cloth or immersion");
  if (vel.size() != body.vn) throw std::invalid_argument("set_velocities: one velocity per vertex");
  for (const auto& q : vel)
    if (!within4(q, Limits::max_speed))
      throw std::invalid_argument("set_velocities: a velocity is not finite or beyond " + range_text(Limits::max_speed) +
                                  " [su/s]");
  std::copy(vel.begin(), vel.end(), impl_->v.begin() + body.v0);
}
void World::set_rigid_velocity(size_t b, const glm::dvec4& linear, const glm::dmat4& angular) {
  auto& body = impl_->bodies.at(b);
  if (body.p.material != Material::Rigid) throw std::invalid_argument("set_rigid_velocity: not a rigid body");
  const double m = Limits::max_speed;
  if (!within4(linear, m) || !within4(angular[0], m) || !within4(angular[1], m) || !within4(angular[2], m) ||
      !within4(angular[3], m))
    throw std::invalid_argument("set_rigid_velocity: a velocity is not finite or beyond " + range_text(m) +
                                " [su/s, 1/s]");
  const glm::dmat4 W = 0.5 * (angular - glm::transpose(angular));
  // L = W J + J W with J in the world frame: R diag(J) R^T.
  glm::dmat4 D(0.0);
  for (int k = 0; k < 4; ++k) D[k][k] = body.J[k];
  const glm::dmat4 Jw = body.R * D * glm::transpose(body.R);
  body.P = body.mass * linear;
  body.L = W * Jw + Jw * W;
}
void World::step() { impl_->step(); }
void World::step_for(double seconds) {
  if (!(seconds > 0)) return;
  impl_->carry += seconds;
  const double dt = impl_->params.dt;
  const auto n = uint64_t(std::floor(impl_->carry / dt));
  impl_->carry -= double(n) * dt;
  for (uint64_t i = 0; i < n; ++i) impl_->step();
}
const std::vector<glm::dvec4>& World::positions(size_t b) const { return impl_->bodies.at(b).out; }
glm::dvec4 World::center(size_t b) const {
  const auto& body = impl_->bodies.at(b);
  if (body.p.material == Material::Rigid) return body.c;
  glm::dvec4 c(0);
  for (const auto& q : body.out) c += q;
  return body.out.empty() ? c : c / double(body.out.size());
}
void World::grab(size_t body, uint32_t vertex, const glm::dvec4& target, double stiffness) {
  auto& g = impl_->grab;
  if (body >= impl_->bodies.size() || vertex >= impl_->bodies[body].vn)
    throw std::out_of_range("grab: no such body or vertex");
  if (!within4(target, Limits::max_coordinate))
    throw std::invalid_argument("grab: the target is not finite or beyond " + range_text(Limits::max_coordinate) +
                                " [su]");
  require_in("grab: stiffness [N/su]", stiffness, 0, Limits::max_stiffness);
  g.on = impl_->bodies[body].p.material != Material::Fixed;
  g.body = uint32_t(body);
  g.vertex = vertex;
  g.target = target;
  g.k = stiffness;
  g.force_on_body = glm::dvec4(0);
}
void World::move_grab(const glm::dvec4& target) {
  if (within4(target, Limits::max_coordinate)) impl_->grab.target = target;
}
void World::release() {
  impl_->grab.on = false;
  impl_->grab.force_on_body = glm::dvec4(0);
}
bool World::grabbing() const { return impl_->grab.on; }
glm::dvec4 World::grab_force() const { return impl_->grab.on ? -impl_->grab.force_on_body : glm::dvec4(0); }
World::Energy World::energy() const { return impl_->energy(); }
World::Stats World::stats() const { return impl_->stats; }
const WorldParams& World::params() const { return impl_->params; }
void World::set_gravity(const glm::dvec4& g) {
  if (!within4(g, Limits::max_gravity))
    throw std::invalid_argument("gravity must be finite and within " + range_text(Limits::max_gravity) + " [su/s^2]");
  impl_->params.gravity = g;
}
double World::stable_step(size_t b) const {
  const auto& body = impl_->bodies.at(b);
  return stable_step_t0(body.bound_mass, body.bound_stiffness);
}
double World::stable_step() const {
  double t = std::numeric_limits<double>::infinity();
  for (size_t b = 0; b < impl_->bodies.size(); ++b) t = std::min(t, stable_step(b));
  return t;
}
double World::element_lower_bound(const glm::dvec4* a, uint8_t na, const glm::dvec4* b, uint8_t nb) {
  return Impl::lower_bound_pts(a, na, b, nb, std::numeric_limits<double>::infinity());
}
double World::step_bound(size_t b) const {
  const auto& body = impl_->bodies.at(b);
  return semi_implicit_step_bound(body.bound_mass, body.bound_stiffness);
}

}  // namespace sb::core::physics
