// string4d: a closed string in R^4, a catalogue knot (plugins/shared/knot_curves.h)
// lifted into the fourth dimension by w = A sin(2 pi m s), s the fraction of the way
// along it. Its (x, y, z) shadow is the knot, but every closed curve in R^4 is unknotted:
// strands may pass each other wherever their w differ, so it can be untied there (thesis
// 6.2.3.1). A curve (dim 4, closed) with its cumulative 4D arc length.
#include <cmath>
#include <string>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "knot_curves.h"
#include "sb_math.h"

namespace {

using sb::math::TAU;

enum Param : uint32_t { KNOT, MIRROR, POINTS, AMPLITUDE, WAVES };

class String4D final : public sb::IObject {
 public:
  explicit String4D(sb::IHost* host)
      : host_(host),
        params_({sb::param_string("knot", "Knot shadow (catalogue name)", "3_1", SB_PARAM_REBUILD),
                 sb::param_bool("mirror", "Mirror image", false, SB_PARAM_REBUILD),
                 sb::param_int("points", "Points", 16, 100000, 400, SB_PARAM_REBUILD),
                 sb::param_double("amplitude", "Amplitude A of w", 0, 100, 0.5, "su", SB_PARAM_REBUILD),
                 sb::param_int("waves", "Waves m of w along the string", 1, 64, 1, SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "string4d build", [&]() -> int32_t {
      const uint32_t n = uint32_t(params_.value(POINTS));
      std::vector<double> xyz;
      std::string error;
      if (!sb::knots::knot_curve(params_.text(KNOT), params_.value(MIRROR) != 0, n, &xyz, &error)) {
        host_->log(SB_LOG_ERROR, ("string4d: knot '" + params_.text(KNOT) + "': " + error).c_str());
        return SB_ERR_INVALID_ARGUMENT;
      }
      const double a = params_.value(AMPLITUDE), m = params_.value(WAVES);
      std::vector<double> pos;
      pos.reserve(size_t(n) * 4);
      for (uint32_t i = 0; i < n; ++i)
        pos.insert(pos.end(), {xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2], a * std::sin(TAU * m * i / n)});
      return sb::knots::add_closed_curve(sink, "string", pos, 4);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "string4d", "String in R^4", "1.0.0",
                  "A closed curve in R^4 whose 3D shadow is a knot; it can be untied in 4D.", sb::create_instance<String4D>);
