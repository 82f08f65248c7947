// Knot polynomials from a diagram's PD tuples: Jones (Kauffman bracket, frontier
// contraction), Alexander (first minor of the Alexander matrix, exact by modular
// interpolation), and identification against a table.
//
// Index
//   [SECTION] Laurent polynomials in A (wrap-around integer arithmetic)
//   [SECTION] Jones: bracket by contraction over a frontier of open arcs
//   [SECTION] Alexander: determinant mod p at many points, interpolated
//   [SECTION] Text and identification
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/knots/knot_diagram.h"

namespace sb::core::knots {
namespace {

// [SECTION] Laurent polynomials in A (wrap-around integer arithmetic)

// Coefficients are computed modulo 2^64 (unsigned wrap-around, a ring homomorphism from Z):
// intermediate sums over ~2^n states may exceed 64 bits, but the final Jones coefficients
// are small, so reading the result back as signed 64-bit integers is exact.
struct APoly {
  std::vector<uint64_t> c;  // c[i] multiplies A^(i - offset)
};

Polynomial trim(int min_power, std::vector<long long> c) {
  size_t b = 0, e = c.size();
  while (b < e && c[b] == 0) ++b;
  while (e > b && c[e - 1] == 0) --e;
  Polynomial p;
  if (b == e) return p;
  p.min_power = min_power + static_cast<int>(b);
  p.coeffs.assign(c.begin() + static_cast<long>(b), c.begin() + static_cast<long>(e));
  return p;
}

// [SECTION] Jones: bracket by contraction over a frontier of open arcs
//
// Why contraction and not the 2^n state sum: a random view of a 9-crossing knot has 20-40
// crossings. Processing crossings one at a time, a partial state is a planar matching of the
// open arcs ("frontier") with a polynomial weight; choosing next the crossing with most arcs
// already open keeps the frontier small (typically <= 12 arcs, <= 132 matchings), so the
// cost is polynomial in practice. Reidemeister simplification is unnecessary on top of it.

struct Slot {
  bool terminal;
  int v;  // terminal: frontier edge label; else slot index 0..3
};

}  // namespace

Polynomial jones(const KnotDiagram& d) {
  const size_t n = d.pd_tuples.size();
  const int comps_no_crossing = static_cast<int>(d.components) - [&] {
    // Components that take part in crossings: classes of edges joined through crossings.
    if (n == 0) return 0;
    std::vector<int> parent(2 * n + 1);
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (const auto& t : d.pd_tuples) {
      parent[find(t[0])] = find(t[2]);
      parent[find(t[1])] = find(t[3]);
    }
    int k = 0;
    for (int e = 1; e <= static_cast<int>(2 * n); ++e) k += find(e) == e;
    return k;
  }();
  const int offset = 3 * static_cast<int>(n) + 2 * static_cast<int>(d.components) + 8;
  const size_t width = static_cast<size_t>(2 * offset + 1);
  // Partial states: partner map over the sorted frontier -> polynomial in A.
  std::vector<int> frontier;               // sorted open edge labels
  std::map<std::vector<int>, APoly> states;
  {
    APoly one;
    one.c.assign(width, 0);
    one.c[static_cast<size_t>(offset)] = 1;
    states.emplace(std::vector<int>{}, std::move(one));
  }
  std::vector<bool> done(n, false);
  auto in_frontier = [&](int e) { return std::binary_search(frontier.begin(), frontier.end(), e); };
  for (size_t step = 0; step < n; ++step) {
    // Greedy: the crossing with most edges already open (ties: lowest index).
    size_t best = n;
    int best_score = -1;
    for (size_t c = 0; c < n; ++c) {
      if (done[c]) continue;
      int score = 0;
      for (int e : d.pd_tuples[c]) score += in_frontier(e);
      if (score > best_score) best_score = score, best = c;
    }
    done[best] = true;
    const std::array<int, 4> s = d.pd_tuples[best];
    std::vector<int> nf;
    for (int e : frontier)
      if (std::find(s.begin(), s.end(), e) == s.end()) nf.push_back(e);
    for (int i = 0; i < 4; ++i)
      if (!in_frontier(s[i]) && std::count(s.begin(), s.end(), s[i]) == 1) nf.push_back(s[i]);
    std::sort(nf.begin(), nf.end());
    auto pos_old = [&](int e) { return static_cast<int>(std::lower_bound(frontier.begin(), frontier.end(), e) - frontier.begin()); };
    auto pos_new = [&](int e) { return static_cast<int>(std::lower_bound(nf.begin(), nf.end(), e) - nf.begin()); };
    std::map<std::vector<int>, APoly> next_states;
    for (auto& [key, poly] : states) {
      auto partner = [&](int e) { return frontier[static_cast<size_t>(key[static_cast<size_t>(pos_old(e))])]; };
      std::array<Slot, 4> link;
      for (int i = 0; i < 4; ++i) {
        const int e = s[i];
        int twin = -1;
        for (int j = 0; j < 4; ++j)
          if (j != i && s[j] == e) twin = j;
        if (twin >= 0) {
          link[i] = {false, twin};
        } else if (in_frontier(e)) {
          const int f = partner(e);
          int js = -1;
          for (int j = 0; j < 4; ++j)
            if (s[j] == f) js = j;
          link[i] = js >= 0 ? Slot{false, js} : Slot{true, f};
        } else {
          link[i] = {true, e};
        }
      }
      for (int smoothing = 0; smoothing < 2; ++smoothing) {
        // X[a,b,c,d]: the A-smoothing joins (a,b)(c,d), the B-smoothing (a,d)(b,c).
        const std::array<int, 4> sm = smoothing == 0 ? std::array<int, 4>{1, 0, 3, 2} : std::array<int, 4>{3, 2, 1, 0};
        std::vector<int> nkey(nf.size(), -1);
        for (size_t i = 0; i < nf.size(); ++i) {
          // Untouched pairs keep their partner.
          const int e = nf[i];
          if (in_frontier(e)) {
            const int f = partner(e);
            if (std::find(s.begin(), s.end(), f) == s.end()) nkey[i] = pos_new(f);
          }
        }
        std::array<bool, 4> seen{};
        for (int i = 0; i < 4; ++i) {
          if (seen[i] || !link[i].terminal) continue;
          int cur = i;
          seen[cur] = true;
          for (;;) {
            const int k = sm[cur];
            seen[k] = true;
            if (link[k].terminal) {
              nkey[pos_new(link[i].v)] = pos_new(link[k].v);
              nkey[pos_new(link[k].v)] = pos_new(link[i].v);
              break;
            }
            cur = link[k].v;
            seen[cur] = true;
          }
        }
        int loops = 0;
        for (int i = 0; i < 4; ++i) {
          if (seen[i]) continue;
          int cur = i;
          do {
            seen[cur] = true;
            const int k = sm[cur];
            seen[k] = true;
            cur = link[k].v;
          } while (!seen[cur]);
          ++loops;
        }
        APoly p = poly;
        // Weight A (A-smoothing) or A^-1, then (-A^2 - A^-2) per closed loop.
        std::vector<uint64_t> shifted(width, 0);
        for (size_t i = 0; i < width; ++i)
          if (p.c[i]) shifted[smoothing == 0 ? i + 1 : i - 1] += p.c[i];
        for (int l = 0; l < loops; ++l) {
          std::vector<uint64_t> m(width, 0);
          for (size_t i = 2; i + 2 < width; ++i)
            if (shifted[i]) m[i + 2] -= shifted[i], m[i - 2] -= shifted[i];
          shifted.swap(m);
        }
        auto [it, fresh] = next_states.try_emplace(nkey);
        if (fresh) it->second.c.assign(width, 0);
        for (size_t i = 0; i < width; ++i) it->second.c[i] += shifted[i];
      }
    }
    states.swap(next_states);
    frontier.swap(nf);
  }
  // Sum of all closed states; divide by one loop (<O> = 1): P / (-A^2 - A^-2) = -A^2 P / (1 + A^4).
  std::vector<uint64_t> total(width, 0);
  for (auto& [key, poly] : states)
    for (size_t i = 0; i < width; ++i) total[i] += poly.c[i];
  int lo_exp = -offset;  // exponent of total[0]
  if (n == 0) {
    std::fill(total.begin(), total.end(), 0);
    total[static_cast<size_t>(offset)] = 1;
  } else {
    std::vector<uint64_t> q(width, 0);
    for (size_t i = 0; i < width; ++i) q[i] = total[i] - (i >= 4 ? q[i - 4] : 0);
    // -A^2 * q
    for (auto& v : q) v = 0 - v;
    total = q;
    lo_exp += 2;
  }
  // Components with no crossing: one loop each.
  const int free_loops = n == 0 ? std::max(0, static_cast<int>(d.components) - 1) : comps_no_crossing;
  for (int l = 0; l < free_loops; ++l) {
    std::vector<uint64_t> m(width + 4, 0);
    for (size_t i = 0; i < width; ++i) m[i + 4] -= total[i], m[i] -= total[i];
    total.assign(m.begin(), m.end());
    lo_exp -= 2;
  }
  // V = (-A^3)^(-w) <D>, then x = t^(1/2) = A^-2: A^e -> x^(-e/2).
  const int w = d.writhe;
  lo_exp += -3 * w;
  const bool negate = (w % 2) != 0;
  std::vector<long long> c;
  int min_x = 0;
  // Walk from the highest A exponent (lowest x power).
  const int hi_exp = lo_exp + static_cast<int>(total.size()) - 1;
  int first = hi_exp;
  while (first >= lo_exp && total[static_cast<size_t>(first - lo_exp)] == 0) --first;
  if (first < lo_exp) return {};
  min_x = -first / 2;
  for (int e = first; e >= lo_exp; e -= 1) {
    const uint64_t v = total[static_cast<size_t>(e - lo_exp)];
    if ((e % 2) != 0) continue;  // odd A powers never occur; skip (they are zero)
    long long sv = static_cast<long long>(v);
    c.push_back(negate ? -sv : sv);
  }
  return trim(min_x, c);
}

// [SECTION] Alexander: determinant mod p at many points, interpolated

namespace {
constexpr uint64_t P = 2305843009213693951ull;  // 2^61 - 1
__extension__ typedef unsigned __int128 U128;  // GCC/Clang 128-bit product for mod-p arithmetic
uint64_t mulm(uint64_t a, uint64_t b) { return static_cast<uint64_t>((static_cast<U128>(a) * b) % P); }
uint64_t addm(uint64_t a, uint64_t b) { return (a + b) % P; }
uint64_t subm(uint64_t a, uint64_t b) { return (a + P - b) % P; }
uint64_t powm(uint64_t a, uint64_t e) {
  uint64_t r = 1;
  for (; e; e >>= 1, a = mulm(a, a))
    if (e & 1) r = mulm(r, a);
  return r;
}
uint64_t invm(uint64_t a) { return powm(a, P - 2); }

uint64_t det_mod(std::vector<std::vector<uint64_t>> m) {
  const size_t n = m.size();
  uint64_t det = 1;
  for (size_t c = 0; c < n; ++c) {
    size_t r = c;
    while (r < n && m[r][c] == 0) ++r;
    if (r == n) return 0;
    if (r != c) std::swap(m[r], m[c]), det = subm(0, det);
    det = mulm(det, m[c][c]);
    const uint64_t inv = invm(m[c][c]);
    for (size_t k = c + 1; k < n; ++k) {
      if (m[k][c] == 0) continue;
      const uint64_t f = mulm(m[k][c], inv);
      for (size_t j = c; j < n; ++j) m[k][j] = subm(m[k][j], mulm(f, m[c][j]));
    }
  }
  return det;
}
}  // namespace

Polynomial alexander(const KnotDiagram& d) {
  const size_t n = d.pd_tuples.size();
  if (n == 0) return d.components <= 1 ? Polynomial{0, {1}} : Polynomial{};
  // Arcs (over-arcs): edges joined where they pass over; broken at under passages.
  std::vector<int> parent(2 * n + 1);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : d.pd_tuples) parent[find(t[1])] = find(t[3]);
  std::map<int, size_t> arc_of_root;
  for (int e = 1; e <= static_cast<int>(2 * n); ++e) arc_of_root.try_emplace(find(e), arc_of_root.size());
  const size_t arcs = arc_of_root.size();
  if (arcs != n) return {};  // a component lying wholly over the rest: split, Delta = 0
  const size_t m = n - 1;    // first minor: drop the last row and column
  // Entry (row = crossing, col = arc) is a + b t with a, b in {-1, 0, 1}, summed.
  std::vector<std::vector<std::pair<long long, long long>>> lin(n, std::vector<std::pair<long long, long long>>(n, {0, 0}));
  for (size_t c = 0; c < n; ++c) {
    const auto& t = d.pd_tuples[c];
    const size_t k = arc_of_root[find(t[1])], i = arc_of_root[find(t[0])], j = arc_of_root[find(t[2])];
    // Fox derivatives of the Wirtinger relation, abelianised: (1 - t) over, t / -1 under.
    lin[c][k].first += 1, lin[c][k].second -= 1;
    if (d.crossings[c].sign > 0)
      lin[c][i].second += 1, lin[c][j].first -= 1;
    else
      lin[c][i].first -= 1, lin[c][j].second += 1;
  }
  if (m == 0) return Polynomial{0, {1}};
  // det is a polynomial of degree <= m in t: evaluate at m + 1 points and interpolate.
  const size_t pts = m + 1;
  std::vector<uint64_t> xs(pts), ys(pts);
  for (size_t p = 0; p < pts; ++p) {
    const uint64_t x = p + 2;
    std::vector<std::vector<uint64_t>> a(m, std::vector<uint64_t>(m));
    for (size_t r = 0; r < m; ++r)
      for (size_t c = 0; c < m; ++c) {
        const auto [u, v] = lin[r][c];
        const uint64_t uu = u >= 0 ? static_cast<uint64_t>(u) : P - static_cast<uint64_t>(-u);
        const uint64_t vv = v >= 0 ? static_cast<uint64_t>(v) : P - static_cast<uint64_t>(-v);
        a[r][c] = addm(uu % P, mulm(vv % P, x));
      }
    xs[p] = x;
    ys[p] = det_mod(std::move(a));
  }
  // Newton divided differences, then expand to monomial coefficients.
  std::vector<uint64_t> dd = ys;
  for (size_t lvl = 1; lvl < pts; ++lvl)
    for (size_t i = pts - 1; i >= lvl; --i)
      dd[i] = mulm(subm(dd[i], dd[i - 1]), invm(subm(xs[i], xs[i - lvl])));
  std::vector<uint64_t> coef(pts, 0);
  for (size_t i = pts; i-- > 0;) {
    // coef = coef * (t - xs[i]) + dd[i]
    std::vector<uint64_t> nc(pts, 0);
    for (size_t j = 0; j + 1 < pts; ++j) {
      nc[j + 1] = addm(nc[j + 1], coef[j]);
      nc[j] = subm(nc[j], mulm(coef[j], xs[i]));
    }
    nc[0] = addm(nc[0], dd[i]);
    coef.swap(nc);
  }
  std::vector<long long> c(pts);
  for (size_t i = 0; i < pts; ++i) c[i] = coef[i] > P / 2 ? -static_cast<long long>(P - coef[i]) : static_cast<long long>(coef[i]);
  Polynomial p = trim(0, c);
  if (p.coeffs.empty()) return p;
  const int span = static_cast<int>(p.coeffs.size()) - 1;
  p.min_power = -(span / 2);
  if (p.coeffs.back() < 0)
    for (auto& v : p.coeffs) v = -v;
  return p;
}

// [SECTION] Text and identification

Polynomial mirror(const Polynomial& p) {
  Polynomial m;
  if (p.coeffs.empty()) return m;
  m.coeffs.assign(p.coeffs.rbegin(), p.coeffs.rend());
  m.min_power = -(p.min_power + static_cast<int>(p.coeffs.size()) - 1);
  return m;
}

std::string to_string(const Polynomial& p, const std::string& var) {
  if (p.coeffs.empty()) return "0";
  std::ostringstream o;
  bool first = true;
  for (size_t i = p.coeffs.size(); i-- > 0;) {
    const long long c = p.coeffs[i];
    if (c == 0) continue;
    const int e = p.min_power + static_cast<int>(i);
    const long long a = c < 0 ? -c : c;
    o << (first ? (c < 0 ? "-" : "") : (c < 0 ? " - " : " + "));
    if (a != 1 || e == 0) o << a;
    if (e != 0) o << var;
    if (e != 0 && e != 1) o << '^' << e;  // streamed: GCC 12 warns falsely on "^" + std::string
    first = false;
  }
  return o.str();
}

std::string to_json(const Polynomial& p) {
  std::ostringstream o;
  o << "{\"min_power\": " << p.min_power << ", \"coeffs\": [";
  for (size_t i = 0; i < p.coeffs.size(); ++i) o << (i ? ", " : "") << p.coeffs[i];
  o << "]}";
  return o.str();
}

namespace {
Polynomial poly_from_json(const nlohmann::json& j) {
  std::vector<long long> c = j.at("coeffs").get<std::vector<long long>>();
  return trim(j.at("min_power").get<int>(), c);
}
// Alexander up to sign and shift: compare the coefficient lists with the sign normalised.
bool same_up_to_unit(const Polynomial& a, const Polynomial& b) {
  if (a.coeffs.size() != b.coeffs.size()) return false;
  if (a.coeffs == b.coeffs) return true;
  for (size_t i = 0; i < a.coeffs.size(); ++i)
    if (a.coeffs[i] != -b.coeffs[i]) return false;
  return true;
}
}  // namespace

namespace {

// A knot table as identify reads it: per knot (in the file's order), its tabulated Jones
// and Alexander polynomials.
struct KnotTable {
  struct Entry {
    std::string name;
    Polynomial jones, alexander;
  };
  std::vector<Entry> knots;
};

std::atomic<size_t> g_table_parses{0};

// Null when the table cannot be read or parsed (a malformed entry spoils the table).
std::shared_ptr<const KnotTable> parse_table(const std::string& table) {
  g_table_parses.fetch_add(1, std::memory_order_relaxed);
  try {
    nlohmann::json j;
    const size_t first = table.find_first_not_of(" \t\r\n");
    if (first != std::string::npos && table[first] == '{') {
      j = nlohmann::json::parse(table);
    } else {
      std::ifstream in(table);
      if (!in) return nullptr;
      j = nlohmann::json::parse(in);
    }
    auto t = std::make_shared<KnotTable>();
    for (const auto& [name, k] : j.at("knots").items())
      t->knots.push_back({name, poly_from_json(k.at("jones")), poly_from_json(k.at("alexander"))});
    return t;
  } catch (const std::exception&) {
    return nullptr;
  }
}

// Tables are read once per path (or JSON text) for the life of the process: identify runs
// on every view change while a user drags, and the file does not change under a session.
std::shared_ptr<const KnotTable> table_for(const std::string& table) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const KnotTable>> tables;
  std::lock_guard lock(mutex);
  auto it = tables.find(table);
  if (it == tables.end()) it = tables.emplace(table, parse_table(table)).first;
  return it->second;
}

}  // namespace

std::optional<std::string> identify(const Polynomial& jones_poly, const Polynomial& alex,
                                    const std::string& table, bool* mirror_out) {
  const std::shared_ptr<const KnotTable> t = table_for(table);
  if (!t) return std::nullopt;
  const Polynomial jm = mirror(jones_poly);
  for (const KnotTable::Entry& k : t->knots) {
    if (!same_up_to_unit(k.alexander, alex)) continue;
    if (k.jones == jones_poly) {
      if (mirror_out) *mirror_out = false;
      return k.name;
    }
    if (k.jones == jm) {
      if (mirror_out) *mirror_out = true;
      return k.name;
    }
  }
  return std::nullopt;
}

size_t knot_table_parses() { return g_table_parses.load(std::memory_order_relaxed); }

}  // namespace sb::core::knots
