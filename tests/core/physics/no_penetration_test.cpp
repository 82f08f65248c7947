// No passage in R^4, checked independently of the World's collision code: a seeded 30 s
// session of random drags on a cloth, a ribbon and a sphere over a floor. After every
// step, plain loops over all pairs of triangles (different pieces, or non-adjacent ones
// of the cloth) with the exact 4D distance check that
//   - no pair is at distance 0 (touching or intersecting), and
//   - no pair can have met during the step: with m the largest vertex motion of one plus
//     that of the other, the distance is >= (d_start + d_end - m) / 2 > 0 all along;
//   - no vertex's motion segment meets another piece's triangle at its start or end pose.
#include <random>

#include <gtest/gtest.h>

#include "core/physics/world.h"
#include "core/proximity.h"
#include "meshes.h"

namespace sb::core::physics {
namespace {

using glm::dvec4;

struct Piece {
  size_t body;
  std::vector<glm::u32vec3> tris;
};

// A lower bound of the triangles' distance: their boxes' gap or their centroid balls' gap.
double box_gap(const dvec4* a, const dvec4* b) {
  dvec4 alo = glm::min(glm::min(a[0], a[1]), a[2]), ahi = glm::max(glm::max(a[0], a[1]), a[2]);
  dvec4 blo = glm::min(glm::min(b[0], b[1]), b[2]), bhi = glm::max(glm::max(b[0], b[1]), b[2]);
  const dvec4 ca = (a[0] + a[1] + a[2]) / 3.0, cb = (b[0] + b[1] + b[2]) / 3.0;
  double ra = 0, rb = 0;
  for (int k = 0; k < 3; ++k) {
    ra = std::max(ra, glm::length(a[k] - ca));
    rb = std::max(rb, glm::length(b[k] - cb));
  }
  return std::max(glm::length(glm::max(glm::max(alo - bhi, blo - ahi), dvec4(0))), glm::length(ca - cb) - ra - rb);
}

TEST(PhysicsNoPenetration, RandomDragsNeverPassAnythingThroughAnything) {
  WorldParams wp;
  wp.dt = 4e-3;  // coarse, to keep 30 s of brute-force checks cheap; the cloth is soft enough
  World w(wp);
  BodyParams rigid;
  rigid.material = Material::Rigid;
  rigid.damping = 0.3;
  BodyParams cloth;
  cloth.material = Material::Cloth;
  cloth.stiffness = 50;
  cloth.shear_stiffness = 10;
  cloth.bend_stiffness = 2;
  cloth.damping = 0.5;
  std::vector<Piece> pieces;
  auto add = [&](const Surface& s, const BodyParams& p) { pieces.push_back({w.add_surface(s, p), s.triangles}); };
  Surface floor;
  floor.positions = {dvec4(-1, -0.4, -1, 0), dvec4(1, -0.4, -1, 0), dvec4(-1, -0.4, 1, 0), dvec4(1, -0.4, 1, 0)};
  floor.triangles = {{0, 1, 3}, {0, 3, 2}};
  add(floor, BodyParams{});
  add(test::sphere(3, 8, 0.15, dvec4(0)), rigid);
  add(test::ribbon(16, 1, 0.08, 0.06, dvec4(0, 0.15, 0, 0), dvec4(0, 1, 0, 0), dvec4(0, 0, 0, 1), dvec4(1, 0, 0, 0)),
      rigid);
  add(test::cloth_grid(5, 0.4, dvec4(-0.2, 0.3, -0.2, 0.02)), cloth);
  const size_t cloth_body = pieces.back().body;

  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<std::vector<dvec4>> prev(pieces.size());
  for (size_t k = 0; k < pieces.size(); ++k) prev[k] = w.positions(pieces[k].body);

  const int steps = int(30.0 / wp.dt), per_drag = int(0.25 / wp.dt);
  dvec4 from(0), to(0);
  uint64_t pairs_checked = 0, exact = 0;
  for (int s = 0; s < steps; ++s) {
    if (s % per_drag == 0) {  // a new drag: a random piece and vertex towards a random point
      const size_t k = 1 + size_t(rng() % 3);
      const uint32_t vtx = uint32_t(rng() % w.positions(pieces[k].body).size());
      from = w.positions(pieces[k].body)[vtx];
      to = dvec4(0.4 * u(rng), 0.4 * u(rng), 0.4 * u(rng), from.w);  // w held, as the hand does
      if (rng() % 4 == 0) w.release();
      else w.grab(pieces[k].body, vtx, from, 200 + 400 * (u(rng) + 1));
    }
    const double t = double(s % per_drag) / per_drag;
    if (w.grabbing()) w.move_grab(from + t * (to - from));
    w.step();

    for (size_t a = 0; a < pieces.size(); ++a)
      for (size_t b = a; b < pieces.size(); ++b) {
        if (a == b && pieces[a].body != cloth_body) continue;
        const auto& pa = w.positions(pieces[a].body);
        const auto& pb = w.positions(pieces[b].body);
        for (size_t i = 0; i < pieces[a].tris.size(); ++i)
          for (size_t j = (a == b ? i + 1 : 0); j < pieces[b].tris.size(); ++j) {
            const auto ta = pieces[a].tris[i], tb = pieces[b].tris[j];
            if (a == b) {
              bool shared = false;
              for (int p = 0; p < 3; ++p)
                for (int q = 0; q < 3; ++q) shared = shared || ta[p] == tb[q];
              if (shared) continue;
            }
            const dvec4 A1[3] = {pa[ta[0]], pa[ta[1]], pa[ta[2]]}, B1[3] = {pb[tb[0]], pb[tb[1]], pb[tb[2]]};
            const dvec4 A0[3] = {prev[a][ta[0]], prev[a][ta[1]], prev[a][ta[2]]};
            const dvec4 B0[3] = {prev[b][tb[0]], prev[b][tb[1]], prev[b][tb[2]]};
            double ma = 0, mb = 0;
            for (int p = 0; p < 3; ++p) {
              ma = std::max(ma, glm::length(A1[p] - A0[p]));
              mb = std::max(mb, glm::length(B1[p] - B0[p]));
            }
            ++pairs_checked;
            const double g1 = box_gap(A1, B1), g0 = box_gap(A0, B0);
            if (g1 > 0 && g0 + g1 - (ma + mb) > 0) continue;
            ++exact;
            const double d1 = triangle_triangle_distance(&A1[0].x, &A1[1].x, &A1[2].x, &B1[0].x, &B1[1].x, &B1[2].x, 4);
            const double d0 = triangle_triangle_distance(&A0[0].x, &A0[1].x, &A0[2].x, &B0[0].x, &B0[1].x, &B0[2].x, 4);
            ASSERT_GT(d1, 0) << "step " << s << " pieces " << a << "," << b << " triangles " << i << "," << j;
            ASSERT_GT(d0 + d1 - (ma + mb), 0) << "step " << s << " pieces " << a << "," << b;
            if (a == b) continue;
            for (int p = 0; p < 3; ++p) {  // vertex paths of a against b's triangle, both poses
              ASSERT_GT(segment_triangle_distance(&A0[p].x, &A1[p].x, &B0[0].x, &B0[1].x, &B0[2].x, 4), 0);
              ASSERT_GT(segment_triangle_distance(&A0[p].x, &A1[p].x, &B1[0].x, &B1[1].x, &B1[2].x, 4), 0);
              ASSERT_GT(segment_triangle_distance(&B0[p].x, &B1[p].x, &A0[0].x, &A0[1].x, &A0[2].x, 4), 0);
              ASSERT_GT(segment_triangle_distance(&B0[p].x, &B1[p].x, &A1[0].x, &A1[1].x, &A1[2].x, 4), 0);
            }
          }
      }
    for (size_t k = 0; k < pieces.size(); ++k) prev[k] = w.positions(pieces[k].body);
  }
  // The session did bring things together (else it proves nothing).
  EXPECT_GT(exact, 1000u);
  EXPECT_GT(w.step_bound(cloth_body), wp.dt);  // the run is stable by construction, not luck
  EXPECT_GT(pairs_checked, 0u);
  RecordProperty("exact_pair_checks", std::to_string(exact));
}

}  // namespace
}  // namespace sb::core::physics
