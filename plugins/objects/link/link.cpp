// link: Hopf link, Whitehead link, Borromean rings and the two-component unlink as closed
// braids, one curve per component; or any link by its PD code (a knot by any code) as
// Regina writes them, built from the diagram (plugins/shared/knot_builder.h).
// Sources and verification: docs/KNOT_CATALOGUE.md, docs/KNOT_CENSUS.md.
#include <string>
#include <vector>

#include <shadowbench/shadowbench.h>

#include "knot_builder.h"
#include "knot_codes.h"
#include "knot_curves.h"

namespace {

enum Param : uint32_t { NAME, POINTS, CODE };

class Link final : public sb::IObject {
 public:
  explicit Link(sb::IHost* host)
      : host_(host),
        params_({sb::param_string("name", "Link (hopf, whitehead, borromean, unlink)", "borromean", SB_PARAM_REBUILD),
                 sb::param_int("points", "Points per component", 16, 300000, 400, SB_PARAM_REBUILD),
                 sb::param_string("code", "PD code (or a knot's DT or Gauss code) instead of the name", "",
                                  SB_PARAM_REBUILD)}) {}

  void destroy() noexcept override { delete this; }
  void* query_interface(const char*) noexcept override { return nullptr; }
  sb::IParameters* parameters() noexcept override { return &params_; }

  int32_t build(sb::IGeometrySink* sink) noexcept override {
    return sb::guard(host_, "link build", [&]() -> int32_t {
      const std::string name = params_.text(NAME), code = params_.text(CODE);
      std::vector<std::vector<double>> parts;
      std::string error;
      if (!code.empty()) {
        sb::knots::LinkCode diagram;
        sb::knots::BuiltLink built;
        if (!sb::knots::read_link_code(code, false, &diagram, &error) ||
            !sb::knots::build_from_pd(diagram.pd, diagram.unknots,
                                      uint32_t(params_.value(POINTS)) * diagram.components, &built, &error)) {
          const std::string why = "link: " + error;
          host_->log(SB_LOG_ERROR, why.c_str());
          return SB_ERR_INVALID_ARGUMENT;
        }
        for (size_t i = 0; i < built.components.size(); ++i) {
          const std::string label = "link component " + std::to_string(i + 1);
          if (const int32_t rc = sb::knots::add_closed_curve(sink, label, built.components[i], 3); rc != SB_OK) return rc;
        }
        return SB_OK;
      }
      if (!sb::knots::link_curves(name, uint32_t(params_.value(POINTS)), &parts, &error)) {
        host_->log(SB_LOG_ERROR, error.c_str());
        return SB_ERR_INVALID_ARGUMENT;
      }
      for (size_t i = 0; i < parts.size(); ++i) {
        const std::string label = name + " component " + std::to_string(i + 1);
        if (const int32_t rc = sb::knots::add_closed_curve(sink, label, parts[i], 3); rc != SB_OK) return rc;
      }
      return SB_OK;
    });
  }

 private:
  sb::IHost* host_;
  sb::ParamTable params_;
};

}  // namespace

SB_DECLARE_PLUGIN(SB_KIND_OBJECT, "link", "Link catalogue", "1.0.0",
                  "Hopf link, Whitehead link, Borromean rings and the unlink, or any link by its PD code, one curve per component.", sb::create_instance<Link>);
