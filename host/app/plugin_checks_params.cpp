// The validator's checks of parameters and deterministic builds (plugin_checks.h).
#include "plugin_checks.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace sb::app::checks {

Result check_params_round_trip(Env& env) {
  Inst in = create(env);
  sb::IParameters* p = in.params();
  if (!p || p->count() == 0) return {Verdict::Skip, "the plugin has no parameters"};
  std::vector<std::string> ids;
  int values = 0;
  for (const ParamInfo& q : param_infos(p)) {
    const SbParamInfo& i = q.info;
    if (!i.id || !*i.id) throw Failure{"parameter " + std::to_string(q.index) + " has no id"};
    for (const char* c = i.id; *c; ++c)
      if (!((*c >= 'a' && *c <= 'z') || (*c >= '0' && *c <= '9') || *c == '_'))
        throw Failure{pname(i) + ": the id is not [a-z0-9_]"};
    if (std::find(ids.begin(), ids.end(), i.id) != ids.end()) throw Failure{pname(i) + " is declared twice"};
    ids.push_back(i.id);
    if (i.type > SB_PARAM_STRING) throw Failure{pname(i) + ": unknown type " + std::to_string(i.type)};
    if (!settable(i)) continue;
    if (i.type == SB_PARAM_STRING) {
      const std::string want = "validator round trip \xc3\xa4";
      expect_status(("set_string " + pname(i)).c_str(), p->set_string(q.index, want.c_str()), SB_OK, in);
      uint32_t needed = 0;
      std::vector<char> buf(want.size() + 16, 'x');
      expect_status(("get_string " + pname(i)).c_str(), p->get_string(q.index, buf.data(), uint32_t(buf.size()), &needed),
                    SB_OK, in);
      if (buf.data() != want || needed != want.size() + 1)
        throw Failure{pname(i) + ": set_string then get_string gave '" + std::string(buf.data()) + "'"};
      char small[5];
      std::memset(small, 'x', sizeof small);
      p->get_string(q.index, small, sizeof small, &needed);
      if (small[4] != '\0' || std::strncmp(small, want.c_str(), 4) != 0)
        throw Failure{pname(i) + ": get_string into a 5-byte buffer did not truncate with a NUL"};
      ++values;
      continue;
    }
    if (!(i.min_value <= i.default_value && i.default_value <= i.max_value))
      throw Failure{pname(i) + ": the default " + std::to_string(i.default_value) + " is outside [" +
                    std::to_string(i.min_value) + ", " + std::to_string(i.max_value) + "]"};
    double got = 0;
    expect_status(("get " + pname(i)).c_str(), p->get(q.index, &got), SB_OK, in);
    if (got != i.default_value)
      throw Failure{pname(i) + ": a new instance holds " + std::to_string(got) + ", not the declared default " +
                    std::to_string(i.default_value)};
    std::vector<double> tries{i.min_value, i.max_value, i.default_value};
    if (i.type == SB_PARAM_DOUBLE) tries.push_back(i.min_value + (i.max_value - i.min_value) * 0.375);
    else if (i.max_value - i.min_value >= 2) tries.push_back(std::round(i.min_value + (i.max_value - i.min_value) / 3));
    for (double v : tries) {
      if (!std::isfinite(v)) continue;
      expect_status(("set " + pname(i)).c_str(), p->set(q.index, v), SB_OK, in);
      expect_status(("get " + pname(i)).c_str(), p->get(q.index, &got), SB_OK, in);
      if (got != v) throw Failure{pname(i) + ": set " + std::to_string(v) + ", got back " + std::to_string(got)};
      ++values;
    }
    p->set(q.index, i.default_value);
  }
  return {Verdict::Pass, std::to_string(values) + " values set and read back over " + std::to_string(ids.size()) +
                             " parameters (ids, defaults within range)"};
}

Result check_params_out_of_range(Env& env) {
  Inst in = create(env);
  sb::IParameters* p = in.params();
  int refused = 0;
  for (const ParamInfo& q : param_infos(p)) {
    const SbParamInfo& i = q.info;
    if (!numeric(i) || !settable(i)) continue;
    double before = 0, got = 0;
    p->get(q.index, &before);
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                       -std::numeric_limits<double>::infinity()}) {
      expect_status(("set(" + std::to_string(bad) + ") on " + pname(i)).c_str(), p->set(q.index, bad),
                    SB_ERR_INVALID_ARGUMENT, in);
      p->get(q.index, &got);
      if (got != before) throw Failure{pname(i) + ": a refused non-finite value changed it to " + std::to_string(got)};
      ++refused;
    }
    // Finite values outside [min, max] are clamped (params.h), never stored as given.
    const double span = i.max_value - i.min_value + 1;
    const std::pair<double, double> outside[] = {{i.max_value + span, i.max_value}, {i.min_value - span, i.min_value}};
    for (auto [v, want] : outside) {
      if (!std::isfinite(v)) continue;
      expect_status(("set(" + std::to_string(v) + ") on " + pname(i)).c_str(), p->set(q.index, v), SB_OK, in);
      p->get(q.index, &got);
      if (got != want)
        throw Failure{pname(i) + ": set(" + std::to_string(v) + ") outside [" + std::to_string(i.min_value) + ", " +
                      std::to_string(i.max_value) + "] left " + std::to_string(got) + ", not the clamped " +
                      std::to_string(want)};
      ++refused;
    }
    p->set(q.index, before);
  }
  if (refused == 0) return {Verdict::Skip, "the plugin has no settable numeric parameters"};
  return {Verdict::Pass, std::to_string(refused) + " out-of-range values: non-finite refused, finite clamped"};
}

namespace {

bool same(const core::Geometry& a, const core::Geometry& b, std::string* where) {
  if (a.surfaces.size() != b.surfaces.size() || a.curves.size() != b.curves.size()) {
    *where = "a different number of parts";
    return false;
  }
  for (size_t s = 0; s < a.surfaces.size(); ++s) {
    if (a.surfaces[s].positions != b.surfaces[s].positions || a.surfaces[s].triangles != b.surfaces[s].triangles) {
      *where = "surface " + std::to_string(s) + " differs";
      return false;
    }
  }
  for (size_t c = 0; c < a.curves.size(); ++c) {
    if (a.curves[c].positions != b.curves[c].positions) {
      *where = "curve " + std::to_string(c) + " differs";
      return false;
    }
  }
  return true;
}

}  // namespace

Result check_build_deterministic(Env& env) {
  if (env.kind() != SB_KIND_OBJECT) return {Verdict::Skip, "only objects build"};
  Inst a = create(env), b = create(env);
  core::Geometry g1, g2, g3, g4;
  for (auto [in, g] : {std::pair{&a, &g1}, {&a, &g2}, {&b, &g3}})
    if (std::string why = build_or_why(*in, g); !why.empty()) throw Failure{"build: " + why};
  std::string where;
  if (!same(g1, g2, &where)) return {Verdict::Fail, "two builds of one instance differ: " + where};
  if (!same(g1, g3, &where)) return {Verdict::Fail, "builds of two instances differ: " + where};
  // A change and back gives the first geometry again.
  for (const ParamInfo& q : param_infos(a.params())) {
    if (!numeric(q.info) || !settable(q.info) || !(q.info.flags & SB_PARAM_REBUILD)) continue;
    double v = 0;
    a.params()->get(q.index, &v);
    const double other = v == q.info.min_value ? q.info.max_value : q.info.min_value;
    if (q.info.type == SB_PARAM_DOUBLE || q.info.max_value - q.info.min_value < 1e6) {
      a.params()->set(q.index, q.info.type == SB_PARAM_DOUBLE ? (v + other) / 2 : v == q.info.min_value ? v + 1 : v - 1);
      core::Geometry changed;
      build_or_why(a, &changed);  // may fail for some values; only the way back matters
      a.params()->set(q.index, v);
      break;
    }
  }
  if (std::string why = build_or_why(a, &g4); !why.empty()) throw Failure{"build after a change and back: " + why};
  if (!same(g1, g4, &where)) return {Verdict::Fail, "a change of a parameter and back gives other geometry: " + where};
  return {Verdict::Pass, "identical geometry from two builds, two instances, and after a change and back"};
}

}  // namespace sb::app::checks
