// knot: any prime knot to 14 crossings by name, or any knot by its PD, DT or Gauss code,
// as a smooth closed curve, with mirror images.
//   - name: Rolfsen's names to 10 crossings (0_1 ... 10_165, KnotInfo's numbering), the
//     DT names to 12 (10a_117, 12n_888) and Regina's census names to 14 (14nh_27433).
//     The 12 catalogue knots (0_1 to 7_1, 8_18, 8_19, 9_33: thesis Figures 3.12 and
//     3.17) keep their hand-made curves (plugins/shared/knot_curves.h); every other name
//     is built from its census diagram (plugins/shared/knot_builder.h).
//   - code: a PD, DT or Gauss code as Regina writes them; it wins over name.
// Sources and verification: docs/KNOT_CATALOGUE.md, docs/KNOT_CENSUS.md.
#include <algorithm>
#include <string>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "knot_builder.h"
#include "knot_census.h"
#include "knot_codes.h"
#include "knot_curves.h"

namespace {

enum Param : uint32_t { NAME, MIRROR, POINTS, CODE };

class Knot final : public sb::IObject {
 public:
  explicit Knot(sb::IHost* host)
      : host_(host),
        params_({sb::param_string("name", "Knot (Rolfsen 3_1 ... 10_165, DT 11a_367, census 14nh_27433)", "3_1",
                                  SB_PARAM_REBUILD),
                 sb::param_bool("mirror", "Mirror image (z -> -z)", false, SB_PARAM_REBUILD),
                 sb::param_int("points", "Points on the curve", 16, 1000000, 400, SB_PARAM_REBUILD),
                 sb::param_string("code", "PD, DT or Gauss code (instead of the name)", "", SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "knot build", [&]() -> int32_t {
      const std::string name = params_.text(NAME), code = params_.text(CODE);
      const bool mirror = params_.value(MIRROR) != 0;
      const uint32_t points = uint32_t(params_.value(POINTS));
      std::string error;
      sb::knots::LinkCode diagram;
      std::string label;
      if (!code.empty()) {
        if (!sb::knots::read_link_code(code, true, &diagram, &error)) return refuse("knot: " + error);
        label = "knot from a " + diagram.read_as + " code";
      } else {
        const std::vector<std::string> catalogue = sb::knots::knot_names();
        if (std::find(catalogue.begin(), catalogue.end(), name) != catalogue.end()) {
          std::vector<double> xyz;
          if (!sb::knots::knot_curve(name, mirror, points, &xyz, &error)) return refuse(error);
          return sb::knots::add_closed_curve(sink, mirror ? name + " (mirror)" : name, xyz, 3);
        }
        const auto census = sb::knots::KnotCensus::load(sb::knots::census_path(host_->assets_dir()), &error);
        if (!census) return refuse("knot '" + name + "': " + error);
        const sb::knots::CensusKnot* k = census->find(name, &error);
        if (!k) return refuse(error);
        if (!sb::knots::census_diagram(k->dt, false, &diagram, &error)) return refuse("knot '" + name + "': " + error);
        label = name;
      }
      sb::knots::BuiltLink built;
      if (!sb::knots::build_from_pd(diagram.pd, diagram.unknots, points, &built, &error))
        return refuse("knot '" + (code.empty() ? name : code) + "': " + error);
      std::vector<double>& xyz = built.components.at(0);
      if (mirror)
        for (size_t i = 2; i < xyz.size(); i += 3) xyz[i] = -xyz[i];
      return sb::knots::add_closed_curve(sink, mirror ? label + " (mirror)" : label, xyz, 3);
    });
  }

 private:
  int32_t refuse(const std::string& why) {
    host_->log(SB_LOG_ERROR, why.c_str());
    return SB_ERR_INVALID_ARGUMENT;
  }

  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "knot", "Knot table", "1.1.0",
                  "Every prime knot to 14 crossings by Rolfsen, DT or census name, or any knot by its PD, DT or Gauss "
                  "code, as a smooth closed curve.",
                  sb::create_instance<Knot>);
