#include "naming.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <mutex>

#include <link/link.h>
#include <snappea/snappeatriangulation.h>
#include <triangulation/dim3.h>

#include "knot_census.h"

namespace sb::core::knots {

namespace {

std::string homfly_of(const regina::Link& l) { return regina::Link(l).homflyAZ().str("a", "z"); }

// Per census knot and chirality: Regina's HOMFLY-PT and volume, computed once per process
// (a drag asks for the same few candidates every frame).
struct CensusCache {
  std::mutex mutex;
  std::map<std::pair<std::string, bool>, std::string> homfly;
  std::map<std::string, double> volume;
  std::map<std::string, std::optional<int>> signature;  // of the census chirality
};
CensusCache& cache() {
  static CensusCache c;
  return c;
}

std::string census_homfly(const sb::knots::CensusKnot& k, bool mirror) {
  {
    std::lock_guard lock(cache().mutex);
    if (auto it = cache().homfly.find({k.name, mirror}); it != cache().homfly.end()) return it->second;
  }
  regina::Link l = regina::Link::fromDT(k.dt);
  if (mirror) l.reflect();
  std::string h = homfly_of(l);
  std::lock_guard lock(cache().mutex);
  return cache().homfly[{k.name, mirror}] = h;
}

std::optional<double> census_volume(const sb::knots::CensusKnot& k) {
  if (!k.hyperbolic()) return std::nullopt;
  {
    std::lock_guard lock(cache().mutex);
    if (auto it = cache().volume.find(k.name); it != cache().volume.end()) return it->second;
  }
  regina::SnapPeaTriangulation s(regina::Link::fromDT(k.dt).complement());
  if (s.isNull() || s.solutionType() != regina::SnapPeaTriangulation::geometric_solution) return std::nullopt;
  const double v = s.volume();
  std::lock_guard lock(cache().mutex);
  return cache().volume[k.name] = v;
}

// Our signature of the census diagram (the mirror image's is its negative).
std::optional<int> census_signature(const sb::knots::CensusKnot& k) {
  {
    std::lock_guard lock(cache().mutex);
    if (auto it = cache().signature.find(k.name); it != cache().signature.end()) return it->second;
  }
  const auto d = diagram_from_pd(regina::Link::fromDT(k.dt).pd(), nullptr);
  const std::optional<int> s = d ? signature(*d) : std::nullopt;
  std::lock_guard lock(cache().mutex);
  return cache().signature[k.name] = s;
}

long long eval_at_minus_one(const Polynomial& p) {
  long long s = 0;
  for (size_t i = 0; i < p.coeffs.size(); ++i) s += ((p.min_power + static_cast<int>(i)) % 2 == 0 ? 1 : -1) * p.coeffs[i];
  return s;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

}  // namespace

std::optional<std::pair<std::string, std::string>> connected_sum_cut(const KnotDiagram& d) {
  const size_t n = d.pd_tuples.size();
  if (d.components != 1 || n < 2 || d.crossings.size() != n) return std::nullopt;
  // The walk along the knot: per passage, its crossing and the label of the edge entering it.
  int max_label = 0;
  for (const auto& t : d.pd_tuples)
    for (int e : t) max_label = std::max(max_label, e);
  std::vector<int> in_cross(static_cast<size_t>(max_label) + 1, -1), out_label(static_cast<size_t>(max_label) + 1, -1);
  for (size_t x = 0; x < n; ++x) {
    const auto& t = d.pd_tuples[x];
    const bool pos = d.crossings[x].sign > 0;
    const int over_in = pos ? t[3] : t[1], over_out = pos ? t[1] : t[3];
    if (in_cross[static_cast<size_t>(t[0])] >= 0 || in_cross[static_cast<size_t>(over_in)] >= 0) return std::nullopt;
    in_cross[static_cast<size_t>(t[0])] = static_cast<int>(x), out_label[static_cast<size_t>(t[0])] = t[2];
    in_cross[static_cast<size_t>(over_in)] = static_cast<int>(x), out_label[static_cast<size_t>(over_in)] = over_out;
  }
  std::vector<int> cross, edge;  // per passage along the knot
  for (int e = d.pd_tuples[0][0]; cross.size() < 2 * n; e = out_label[static_cast<size_t>(e)]) {
    if (e < 1 || e > max_label || in_cross[static_cast<size_t>(e)] < 0) return std::nullopt;
    cross.push_back(in_cross[static_cast<size_t>(e)]);
    edge.push_back(e);
  }
  const size_t m = 2 * n;
  // The PD of the passages [from, from + len) closed up: edges relabelled 1, 2, ... along it.
  auto factor = [&](size_t from, size_t len) {
    std::map<int, int> label;
    for (size_t k = 0; k < len; ++k) label[edge[(from + k) % m]] = static_cast<int>(k + 1);
    label[edge[(from + len) % m]] = 1;
    std::vector<bool> in(n, false);
    for (size_t k = 0; k < len; ++k) in[static_cast<size_t>(cross[(from + k) % m])] = true;
    std::string pd = "[";
    for (size_t x = 0; x < n; ++x) {
      if (!in[x]) continue;
      pd += pd.size() > 1 ? ",[" : "[";
      for (int i = 0; i < 4; ++i) {
        if (i) pd += ',';
        pd += std::to_string(label.at(d.pd_tuples[x][static_cast<size_t>(i)]));
      }
      pd += "]";
    }
    return pd + "]";
  };
  // A circle meeting the diagram in two points cuts the walk into two words, each using
  // both passages of each of its crossings (a Gauss sub-word closed under labels).
  for (size_t from = 0; from < m; ++from) {
    std::vector<char> seen(n, 0);
    int open = 0;
    for (size_t len = 1; len + 2 <= m; ++len) {
      const size_t x = static_cast<size_t>(cross[(from + len - 1) % m]);
      open += seen[x] ? -1 : 1;
      seen[x] = 1;
      if (open == 0) return std::pair{factor(from, len), factor((from + len) % m, m - len)};
    }
  }
  return std::nullopt;
}

std::string regina_homfly(const std::string& pd) { return homfly_of(regina::Link::fromPD(pd)); }

Polynomial regina_jones(const std::string& pd) {
  regina::Link l = regina::Link::fromPD(pd);
  const auto& j = l.jones();
  Polynomial p;
  if (j.isZero()) return p;
  p.min_power = static_cast<int>(j.minExp());
  for (long e = j.minExp(); e <= j.maxExp(); ++e) p.coeffs.push_back(j[e].longValue());
  return p;
}

namespace {
KnotIdentity identify(const KnotDiagram& d, const Polynomial& jones, const std::optional<Polynomial>& alexander,
                      const std::string& census_path, bool with_volume, bool with_regina);

}  // namespace

KnotIdentity identify_diagram(const KnotDiagram& d, const Polynomial& jones, const std::optional<Polynomial>& alexander,
                              const std::string& census_path, bool with_volume, bool with_regina) {
  KnotIdentity id;
  try {
    return identify(d, jones, alexander, census_path, with_volume, with_regina);
  } catch (const std::exception& e) {
    id.error = std::string("naming failed: ") + e.what();
    id.verdict = "not named (" + id.error + ")";
    return id;
  }
}

namespace {

KnotIdentity identify(const KnotDiagram& d, const Polynomial& jones, const std::optional<Polynomial>& alexander,
                      const std::string& census_path, bool with_volume, bool with_regina) {
  KnotIdentity id;
  id.components = d.components;
  id.signature = signature(d);
  if (alexander) {
    id.determinant = std::llabs(eval_at_minus_one(*alexander));
  } else {
    std::complex<double> v = 0;  // V(t = -1): x = t^(1/2) = i
    for (size_t k = 0; k < jones.coeffs.size(); ++k)
      v += static_cast<double>(jones.coeffs[k]) * std::pow(std::complex<double>(0, 1), jones.min_power + static_cast<int>(k));
    id.determinant = std::llround(std::abs(v));
  }
  for (uint32_t i = 0; i < d.components; ++i)
    for (uint32_t j = i + 1; j < d.components; ++j) {
      int twice = 0;
      for (const Crossing& c : d.crossings)
        if ((c.over_component == i && c.under_component == j) || (c.over_component == j && c.under_component == i))
          twice += c.sign;
      id.linking.push_back(twice / 2);
    }

  // Regina: simplify the view's diagram, then HOMFLY-PT of the simplified one.
  std::optional<regina::Link> simple;
  try {
    if (!d.crossings.empty() && with_regina) {
      simple = regina::Link::fromPD(d.pd);
      simple->intelligentSimplify();
      id.simplified_crossings = static_cast<uint32_t>(simple->size());
      id.simplified_pd = simple->size() ? simple->pd() : "";
      id.homfly = homfly_of(*simple);
    } else if (d.crossings.empty()) {
      id.homfly = d.components == 1 ? "1" : "";
    }
  } catch (const std::exception& e) {
    id.error = std::string("Regina: ") + e.what();
  }

  if (d.components != 1 || !alexander) {
    id.verdict = "a link of " + std::to_string(d.components) + " components";
    return id;
  }
  if (!with_regina && !d.crossings.empty()) {
    // The fast path cannot tell the unknot from a large diagram of it; the census lookup decides.
  } else if (d.crossings.empty() || (simple && id.error.empty() && id.simplified_crossings == 0)) {
    id.verdict = "the unknot";
    id.name = "0_1";
    return id;
  }
  if (jones == Polynomial{0, {1}} && *alexander == Polynomial{0, {1}}) {
    if (!with_regina) {
      id.verdict = "its Jones and Alexander polynomials are the unknot's";
      return id;
    }
    id.verdict = "not simplified to the unknot here, though its Jones and Alexander polynomials are the unknot's";
    return id;
  }
  // A simplified diagram that splits along a circle meeting it twice is a connected sum;
  // with two knotted factors the knot is composite (genus adds), whatever its polynomials.
  if (simple && id.error.empty() && simple->size() >= 6) {
    const auto dd = diagram_from_pd(simple->pd(), nullptr);
    const auto cut = dd ? connected_sum_cut(*dd) : std::nullopt;
    if (cut) {
      std::vector<std::string> knotted;
      for (const std::string& pd : {cut->first, cut->second}) {
        const auto f = diagram_from_pd(pd, nullptr);
        if (!f) continue;
        const KnotIdentity fi = identify(*f, knots::jones(*f), knots::alexander(*f), census_path, false, true);
        if (fi.name == "0_1") continue;
        if (!fi.factors.empty())
          knotted.insert(knotted.end(), fi.factors.begin(), fi.factors.end());
        else
          knotted.push_back(!fi.name.empty() ? fi.name + (!fi.chirality_known ? "" : fi.mirror ? " (mirror image)" : "")
                            : !fi.candidates.empty() ? "one of " + joined(fi.candidates)
                                                     : "an unnamed knot of " + std::to_string(fi.simplified_crossings) +
                                                           " crossings");
      }
      if (knotted.size() >= 2) {
        id.factors = knotted;
        std::string sum;
        for (size_t i = 0; i < knotted.size(); ++i) sum += (i ? " # " : "") + knotted[i];
        id.verdict = "not a prime knot of up to 14 crossings: the connected sum " + sum +
                     " (its simplified diagram splits into these factors)";
        return id;
      }
    }
  }
  std::string err;
  const auto census = sb::knots::KnotCensus::load(census_path, &err);
  if (!census) {
    id.verdict = "not named: " + err;
    return id;
  }
  const std::string alex = sb::knots::key_text(alexander->min_power, alexander->coeffs);
  const Polynomial mj = mirror(jones);
  struct Candidate {
    const sb::knots::CensusKnot* knot;
    bool mirror;
  };
  std::vector<Candidate> cs;
  for (const auto* k : census->with_keys(sb::knots::key_text(jones.min_power, jones.coeffs), alex)) cs.push_back({k, false});
  for (const auto* k : census->with_keys(sb::knots::key_text(mj.min_power, mj.coeffs), alex)) cs.push_back({k, true});
  // HOMFLY-PT, where Regina gave one, must agree too (it tells more chiralities apart).
  std::string shared = "Jones and Alexander";
  if (!id.homfly.empty() && !cs.empty()) {
    std::vector<Candidate> keep;
    for (const Candidate& c : cs)
      if (census_homfly(*c.knot, c.mirror) == id.homfly) keep.push_back(c);
    cs = keep;
    shared = "Jones, Alexander and HOMFLY-PT";
  }
  // The signature changes sign under mirror image: it tells chiralities (and some knots) apart.
  if (id.signature && !cs.empty()) {
    std::vector<Candidate> keep;
    for (const Candidate& c : cs) {
      const auto s = census_signature(*c.knot);
      if (!s || (c.mirror ? -*s : *s) == *id.signature) keep.push_back(c);
    }
    cs = keep;
    shared = shared == "Jones and Alexander" ? "Jones, Alexander and signature"
                                             : "Jones, Alexander, HOMFLY-PT and signature";
  }
  // Distinct knots left (a knot may remain in both chiralities).
  std::vector<const sb::knots::CensusKnot*> knots;
  for (const Candidate& c : cs)
    if (std::find(knots.begin(), knots.end(), c.knot) == knots.end()) knots.push_back(c.knot);
  if (knots.size() > 1) {
    // Volumes tell apart some that share the polynomials (never mutants: they share it).
    std::map<long long, std::vector<const sb::knots::CensusKnot*>> by_volume;
    bool all = true;
    for (const auto* k : knots) {
      const auto v = census_volume(*k);
      if (!v) all = false;
      by_volume[v ? std::llround(*v * 1e6) : -1].push_back(k);
    }
    if (with_volume && all && by_volume.size() > 1 && simple && simple->size() <= 40) {
      try {
        regina::SnapPeaTriangulation s(simple->complement());
        if (!s.isNull() && s.solutionType() == regina::SnapPeaTriangulation::geometric_solution) {
          auto it = by_volume.find(std::llround(s.volume() * 1e6));
          if (it != by_volume.end()) knots = it->second, shared += " and volume";
        }
      } catch (const std::exception&) {
      }
    }
  }
  if (knots.empty()) {
    id.verdict = "not a prime knot of up to 14 crossings (no census knot has these invariants; perhaps a composite "
                 "knot whose factors this diagram does not show, or one of more crossings)";
    return id;
  }
  if (knots.size() > 1) {
    for (const auto* k : knots) id.candidates.push_back(k->display_name());
    id.verdict = "one of " + joined(id.candidates) + " (they share " + shared +
                 (shared.find("HOMFLY") != std::string::npos ? ", as mutants do)" : ")");
    return id;
  }
  const auto* k = knots[0];
  id.name = k->display_name();
  id.census_name = k->name;
  bool direct = false, mirrored = false;
  for (const Candidate& c : cs)
    if (c.knot == k) (c.mirror ? mirrored : direct) = true;
  id.mirror = mirrored && !direct;
  id.chirality_known = direct != mirrored;
  if (with_volume) id.volume = census_volume(*k);
  id.verdict = id.name + (k->name != id.name ? " (census " + k->name + ")" : "");
  if (!id.chirality_known)
    id.verdict += ", chirality not told by these invariants (they equal the mirror image's)";
  else if (id.mirror)
    id.verdict += ", mirror image";
  return id;
}

}  // namespace

}  // namespace sb::core::knots
