// fermat: Hanson's picture of the Fermat curve z1^n + z2^n = 1 in C^2 = R^4 (A. J. Hanson,
// "A construction for computer visualization of certain complex curves", Notices AMS 41
// (1994) 1156-1163). With z = x + iy, x in [-a, a], y in [0, pi/2],
//   z1 = e^(2 pi i k1 / n) cosh(z)^(2/n),  z2 = e^(2 pi i k2 / n) (-i sinh z)^(2/n)
// satisfy z1^n + z2^n = cosh^2 z - sinh^2 z = 1 for each of the n^2 phase pairs (k1, k2).
// The n^2 patches meet along their y = 0 and y = pi/2 edges (with x -> -x); the shared
// samples are welded by position, so the mesh is one manifold: the affine curve cut off
// at |x| = a, a surface of genus (n-1)(n-2)/2 with n boundary circles, chi = n (2 - n).
// A complex curve: orientable (the patches are holomorphic images of the (x,y) strip,
// all counter-clockwise) and embedded (smooth affine curve).
// (u, v) = (x, y) of the first patch a welded vertex came from. Default n = 3, 16 x 8
// per patch: 2304 triangles.
#include <cmath>
#include <complex>
#include <array>
#include <map>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "surface_grid.h"
#include "sb_math.h"

namespace {

using sb::math::PI;
using C = std::complex<double>;

enum Param : uint32_t { N, RES_X, RES_Y, EXTENT, SCALE };

class Fermat final : public sb::IObject {
 public:
  explicit Fermat(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("n", "Degree n", 2, 8, 3, SB_PARAM_REBUILD),
                 sb::param_int("resolution_u", "Steps in x per patch (even)", 2, 126, 16, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Steps in y per patch", 1, 126, 8, SB_PARAM_REBUILD),
                 sb::param_double("extent", "Cut-off |x| <= a", 0.05, 4, 1, "", SB_PARAM_REBUILD),
                 sb::param_double("scale", "Scale", 0.01, 100, 1, "su", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "fermat build", [&]() -> int32_t {
      const int n = int(params_.value(N));
      const uint32_t mx = 2 * ((uint32_t(params_.value(RES_X)) + 1) / 2), my = uint32_t(params_.value(RES_Y));
      const double a = params_.value(EXTENT), k = params_.value(SCALE), e = 2.0 / n;
      sg::Mesh out;
      // Welding: vertices on a lattice of cell 1e-7 * scale (samples are >= 1e-3 apart); a match is looked for in the
      // 3^4 neighbouring cells, so rounding across a cell wall cannot split a vertex.
      const double cell = 1e-7 * k;
      std::map<std::array<long long, 4>, uint32_t> lattice;
      auto cell_of = [&](const sg::Vec4& p) {
        return std::array<long long, 4>{std::llround(p[0] / cell), std::llround(p[1] / cell), std::llround(p[2] / cell),
                                        std::llround(p[3] / cell)};
      };
      auto find = [&](const sg::Vec4& p) -> long {
        const auto c = cell_of(p);
        for (int d = 0; d < 81; ++d) {
          std::array<long long, 4> q = c;
          int r = d;
          for (int i = 0; i < 4; ++i, r /= 3) q[i] += r % 3 - 1;
          auto it = lattice.find(q);
          if (it != lattice.end()) return long(it->second);
        }
        return -1;
      };
      for (int k1 = 0; k1 < n; ++k1)
        for (int k2 = 0; k2 < n; ++k2) {
          const C ph1 = std::polar(1.0, 2 * PI * k1 / n), ph2 = std::polar(1.0, 2 * PI * k2 / n);
          auto point = [&](double x, double y, C* z1, C* z2) {
            const C z(x, y), ch = std::cosh(z), sh = std::sinh(z);
            // cosh(i pi/2) is 6e-17 in doubles, whose 2/n-th power is far from 0: snap the
            // branch points so the n patches meeting there weld.
            *z1 = std::abs(ch) < 1e-12 ? C(0) : ph1 * std::pow(ch, e);
            *z2 = std::abs(sh) < 1e-12 ? C(0) : ph2 * std::pow(C(0, -1) * sh, e);
          };
          auto f = [&](double x, double y) {
            C z1, z2;
            point(x, y, &z1, &z2);
            const C z(x, y), ch = std::cosh(z), sh = std::sinh(z);
            sg::Sample s;
            s.p = {k * z1.real(), k * z1.imag(), k * z2.real(), k * z2.imag()};
            // Holomorphic: d/dx = f'(z), d/dy = i f'(z), f' = (2/n) z1 tanh z, (2/n) z2 coth z.
            C d1, d2;
            if (std::abs(ch) > 1e-9 && std::abs(sh) > 1e-9) {
              d1 = e * z1 * sh / ch;
              d2 = e * z2 * ch / sh;
            } else {
              // A branch point of the power map (z1 = 0 or z2 = 0): one-sided differences
              // into the strip, where the parametrisation is regular.
              const double h = 1e-5, sx = x > 0 ? -h : h;
              C a1, a2;
              point(x + sx, y, &a1, &a2);
              d1 = (a1 - z1) / sx;
              d2 = (a2 - z2) / sx;
            }
            const C i(0, 1);
            s.du = {k * d1.real(), k * d1.imag(), k * d2.real(), k * d2.imag()};
            s.dv = {k * (i * d1).real(), k * (i * d1).imag(), k * (i * d2).real(), k * (i * d2).imag()};
            return s;
          };
          sg::GridSpec g;
          g.nu = mx;
          g.nv = my;
          g.u0 = -a;
          g.u1 = a;
          g.v1 = PI / 2;
          sg::Mesh patch;
          sg::build_grid(g, f, &patch);
          std::vector<uint32_t> remap(patch.vertex_count());
          for (uint32_t v = 0; v < patch.vertex_count(); ++v) {
            const sg::Vec4 p{patch.pos[4 * v], patch.pos[4 * v + 1], patch.pos[4 * v + 2], patch.pos[4 * v + 3]};
            const long hit = find(p);
            if (hit >= 0) {
              remap[v] = uint32_t(hit);
              continue;
            }
            sg::Sample s;
            for (int c = 0; c < 4; ++c) {
              s.p[c] = p[c];
              s.du[c] = patch.tu[4 * v + c];
              s.dv[c] = patch.tv[4 * v + c];
            }
            remap[v] = out.add_vertex(s, patch.uv[2 * v], patch.uv[2 * v + 1]);
            lattice.emplace(cell_of(p), remap[v]);
          }
          for (size_t t = 0; t + 2 < patch.tri.size(); t += 3)
            out.add_triangle(remap[patch.tri[t]], remap[patch.tri[t + 1]], remap[patch.tri[t + 2]]);
        }
      const SbSurface s = out.surface("Fermat curve", SB_SURFACE_ORIENTABLE | SB_SURFACE_EMBEDDED, n * (2 - n));
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "fermat", "Fermat surface z1^n + z2^n = 1", "1.0.0",
                  "Hanson's n^2 patches of the complex Fermat curve z1^n + z2^n = 1 in C^2 = R^4.", sb::create_instance<Fermat>);
