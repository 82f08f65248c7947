// flat_torus: the Clifford torus x(u,v) = (a cos u, a sin u, b cos v, b sin v) in R^4
// (thesis 6.2.3.3). Flat, embedded, and its 3D shadow self-intersects in most views.
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

namespace {

constexpr double TAU = 6.283185307179586;

enum Param : uint32_t { RES_U, RES_V, RADIUS_U, RADIUS_V };

class FlatTorus final : public sb::IObject {
 public:
  explicit FlatTorus(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("resolution_u", "Resolution in u", 3, 1024, 30, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Resolution in v", 3, 1024, 30, SB_PARAM_REBUILD),
                 sb::param_double("radius_u", "Radius of the (x,y) circle", 0.01, 100, 1, "su", SB_PARAM_REBUILD),
                 sb::param_double("radius_v", "Radius of the (z,w) circle", 0.01, 100, 1, "su", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "flat_torus build", [&]() -> int32_t {
      const uint32_t nu = uint32_t(params_.value(RES_U)), nv = uint32_t(params_.value(RES_V));
      const double a = params_.value(RADIUS_U), b = params_.value(RADIUS_V);
      std::vector<double> pos, uv, tu, tv;
      pos.reserve(size_t(nu) * nv * 4);
      // The grid wraps in both directions, so vertex (i, j) is shared, never duplicated:
      // the mesh is closed and manifold with Euler characteristic 0.
      for (uint32_t j = 0; j < nv; ++j) {
        const double v = TAU * j / nv;
        for (uint32_t i = 0; i < nu; ++i) {
          const double u = TAU * i / nu;
          pos.insert(pos.end(), {a * std::cos(u), a * std::sin(u), b * std::cos(v), b * std::sin(v)});
          uv.insert(uv.end(), {u, v});
          tu.insert(tu.end(), {-a * std::sin(u), a * std::cos(u), 0.0, 0.0});
          tv.insert(tv.end(), {0.0, 0.0, -b * std::sin(v), b * std::cos(v)});
        }
      }
      std::vector<uint32_t> tri;
      tri.reserve(size_t(nu) * nv * 6);
      auto at = [&](uint32_t i, uint32_t j) { return (j % nv) * nu + (i % nu); };
      for (uint32_t j = 0; j < nv; ++j) {
        for (uint32_t i = 0; i < nu; ++i) {
          tri.insert(tri.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1)});
          tri.insert(tri.end(), {at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
      }
      SbSurface s{};
      s.struct_size = sizeof s;
      s.name = "Clifford torus";
      s.dim = 4;
      s.vertex_count = nu * nv;
      s.positions = pos.data();
      s.uv = uv.data();
      s.tangent_u = tu.data();
      s.tangent_v = tv.data();
      s.triangle_count = uint32_t(tri.size() / 3);
      s.triangles = tri.data();
      s.grid_u = nu;
      s.grid_v = nv;
      s.flags = SB_SURFACE_WRAP_U | SB_SURFACE_WRAP_V | SB_SURFACE_CLOSED | SB_SURFACE_ORIENTABLE |
                SB_SURFACE_EMBEDDED;
      s.euler_characteristic = 0;
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "flat_torus", "Flat (Clifford) torus", "1.0.0",
                  "The Clifford torus (cos u, sin u, cos v, sin v) in R^4.", sb::create_instance<FlatTorus>);
