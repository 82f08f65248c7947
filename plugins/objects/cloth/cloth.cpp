// cloth: a flat rectangular patch in the (x, y) plane with z = w = 0, the starting shape
// of the thesis' 4D cloth (6.2.2.1): a disc, orientable, with one boundary loop, chi = 1.
// Grid (nu + 1) by (nv + 1), u fastest; u, v are the (x, y) coordinates themselves.
// Default 20 x 20: 800 triangles.
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "surface_grid.h"

namespace {

enum Param : uint32_t { RES_U, RES_V, SIZE_U, SIZE_V };

class Cloth final : public sb::IObject {
 public:
  explicit Cloth(sb::IHost* host)
      : host_(host),
        params_({sb::param_int("resolution_u", "Steps in x", 1, 1023, 20, SB_PARAM_REBUILD),
                 sb::param_int("resolution_v", "Steps in y", 1, 1023, 20, SB_PARAM_REBUILD),
                 sb::param_double("size_u", "Size in x", 0.001, 100, 2, "su", SB_PARAM_REBUILD),
                 sb::param_double("size_v", "Size in y", 0.001, 100, 2, "su", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "cloth build", [&]() -> int32_t {
      const uint32_t nu = uint32_t(params_.value(RES_U)), nv = uint32_t(params_.value(RES_V));
      const double a = 0.5 * params_.value(SIZE_U), b = 0.5 * params_.value(SIZE_V);
      auto f = [](double u, double v) {
        sg::Sample s;
        s.p = {u, v, 0, 0};
        s.du = {1, 0, 0, 0};
        s.dv = {0, 1, 0, 0};
        return s;
      };
      sg::GridSpec g;
      g.nu = nu;
      g.nv = nv;
      g.u0 = -a;
      g.u1 = a;
      g.v0 = -b;
      g.v1 = b;
      sg::Mesh m;
      sg::build_grid(g, f, &m);
      m.grid_u = nu + 1;
      m.grid_v = nv + 1;
      const SbSurface s = m.surface("cloth", SB_SURFACE_ORIENTABLE | SB_SURFACE_EMBEDDED, 1);
      return sink->add_surface(&s);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "cloth", "Flat cloth patch", "1.0.0",
                  "A flat rectangular patch at w = 0, for 4D cloth.", sb::create_instance<Cloth>);
