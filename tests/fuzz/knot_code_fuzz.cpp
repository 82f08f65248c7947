// libFuzzer entry for knot and link codes (`knot:code=`, `link:code=`; knot_codes.h) and
// the curves built from them (knot_builder.h): any text must give a diagram whose curves
// are finite, or an error sentence, never a crash, a sanitizer report or a long build.
// Text after "name:" is a knot name, looked up in the census as `knot:name=` does.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "knot_builder.h"
#include "knot_census.h"
#include "knot_codes.h"

namespace {

void check_name(const std::string& name) {
  std::string error;
  static const auto census = sb::knots::KnotCensus::load(SB_KNOT_CENSUS, &error);
  if (!census) std::abort();
  const sb::knots::CensusKnot* k = census->find(name, &error);
  if (!k) {
    if (error.empty() && name != "0_1" && name != "unknot") std::abort();  // the unknot has no diagram
    return;
  }
  sb::knots::LinkCode diagram;
  sb::knots::BuiltLink built;
  if (!sb::knots::census_diagram(k->dt, false, &diagram, &error) ||
      !sb::knots::build_from_pd(diagram.pd, diagram.unknots, 64, &built, &error))
    std::abort();  // every census knot builds
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string code(reinterpret_cast<const char*>(data), size);
  if (code.rfind("name:", 0) == 0) return check_name(code.substr(5)), 0;
  sb::knots::LinkCode knot, diagram;
  std::string knot_error, error;
  const bool is_knot = sb::knots::read_link_code(code, true, &knot, &knot_error);
  if (!is_knot && knot_error.empty()) std::abort();  // every refusal says why
  if (!sb::knots::read_link_code(code, false, &diagram, &error)) {
    if (error.empty() || is_knot) std::abort();
    return 0;
  }
  if (diagram.pd.size() > sb::knots::CODE_MAX_CROSSINGS || is_knot != (diagram.components == 1)) std::abort();
  sb::knots::BuiltLink built;
  if (!sb::knots::build_from_pd(diagram.pd, diagram.unknots, 64, &built, &error)) {
    if (error.empty()) std::abort();
    return 0;
  }
  if (built.components.size() != diagram.components) std::abort();
  for (const auto& c : built.components)
    for (double v : c)
      if (!std::isfinite(v)) std::abort();
  return 0;
}
