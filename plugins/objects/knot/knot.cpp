// knot: the knot catalogue by Rolfsen name, 12 knots: every one from 0_1 to 7_1, and 8_18,
// 8_19, 9_33 (thesis Figures 3.12 and 3.17), as smooth closed curves, with mirror images.
// Sources and verification: docs/KNOT_CATALOGUE.md; the curves: plugins/shared/knot_curves.h.
#include <string>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "knot_curves.h"

namespace {

enum Param : uint32_t { NAME, MIRROR, POINTS };

class Knot final : public sb::IObject {
 public:
  explicit Knot(sb::IHost* host)
      : host_(host),
        params_({sb::param_string("name", "Knot (Rolfsen name, e.g. 3_1, 4_1, 9_33)", "3_1", SB_PARAM_REBUILD),
                 sb::param_bool("mirror", "Mirror image (z -> -z)", false, SB_PARAM_REBUILD),
                 sb::param_int("points", "Points on the curve", 16, 1000000, 400, SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "knot build", [&]() -> int32_t {
      const std::string name = params_.text(NAME);
      const bool mirror = params_.value(MIRROR) != 0;
      std::vector<double> xyz;
      std::string error;
      if (!sb::knots::knot_curve(name, mirror, uint32_t(params_.value(POINTS)), &xyz, &error)) {
        host_->log(SB_LOG_ERROR, error.c_str());
        return SB_ERR_INVALID_ARGUMENT;
      }
      return sb::knots::add_closed_curve(sink, mirror ? name + " (mirror)" : name, xyz, 3);
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "knot", "Knot catalogue", "1.0.0",
                  "12 knots of the Rolfsen table by name (0_1, 3_1 to 7_1, 8_18, 8_19, 9_33) as smooth closed curves.", sb::create_instance<Knot>);
