// hello_curve: the example plugin of docs/ABI.md. A trefoil knot as a closed curve in
// R^3, with its resolution as a parameter. It compiles with plugin_api/include alone.
//
// Built alone, from the checkout's root:
//   g++ -std=c++17 -shared -fPIC -fvisibility=hidden -fvisibility-inlines-hidden -fno-gnu-unique
//     -I plugin_api/include docs/example_plugin/hello_curve.cpp -o hello_curve.so
//   shadowbench --plugin-dir . --object hello_curve:points=200
#include <cmath>
#include <vector>

#include <shadowbench/shadowbench.h>

namespace {

class HelloCurve final : public sb::IObject {
 public:
  explicit HelloCurve(sb::IHost* host)
      : host_(host), params_({sb::param_int("points", "Points on the curve", 12, 100000, 120, SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    // guard turns an exception (e.g. std::bad_alloc) into SB_ERR_EXCEPTION.
    return sb::guard(host_, "build", [&]() -> int32_t {
      const int n = int(params_.value(0));
      std::vector<double> xyz;
      for (int i = 0; i < n; ++i) {
        const double t = 6.283185307179586 * i / n;
        xyz.insert(xyz.end(), {std::sin(t) + 2 * std::sin(2 * t), std::cos(t) - 2 * std::cos(2 * t), -std::sin(3 * t)});
      }
      SbCurve c{};
      c.struct_size = sizeof c;
      c.name = "trefoil";
      c.dim = 3;
      c.point_count = uint32_t(n);
      c.positions = xyz.data();
      c.closed = 1;
      return sink->add_curve(&c);  // the host copies the points before this returns
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "hello_curve", "Hello curve (trefoil)", "1.0.0",
                  "The example plugin from docs/ABI.md: a trefoil knot.", sb::create_instance<HelloCurve>);
