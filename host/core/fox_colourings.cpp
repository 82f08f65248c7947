#include "fox_colourings.h"

#include <algorithm>
#include <cassert>
#include <climits>
#include <cmath>
#include <tuple>

#include "union_find.h"

namespace sb::core {

bool FoxRelation::operator<(const FoxRelation& o) const {
  return std::tie(over, back, front) < std::tie(o.over, o.back, o.front);
}

std::vector<uint32_t> merge_trivial_relations(std::vector<FoxRelation>* rels, size_t generators, bool odd_modulus,
                                              size_t* count) {
  UnionFind uf(generators);
  for (bool changed = true; changed;) {
    changed = false;
    for (const FoxRelation& r : *rels) {
      const uint32_t o = uf.find(r.over), b = uf.find(r.back), f = uf.find(r.front);
      if (o == b && o != f) uf.unite(o, f), changed = true;
      else if (o == f && o != b) uf.unite(o, b), changed = true;
      else if (odd_modulus && b == f && o != b) uf.unite(o, b), changed = true;
    }
  }
  std::vector<uint32_t> id(generators, UINT32_MAX), of(generators);
  uint32_t n = 0;
  for (size_t i = 0; i < generators; ++i) {
    uint32_t& r = id[uf.find(uint32_t(i))];
    if (r == UINT32_MAX) r = n++;
    of[i] = r;
  }
  std::vector<FoxRelation> out;
  for (const FoxRelation& r : *rels) {
    const FoxRelation q{of[r.over], of[r.back], of[r.front]};
    if (q.over == q.back && q.back == q.front) continue;  // says nothing
    out.push_back(q);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  *rels = std::move(out);
  *count = n;
  return of;
}

namespace {

// A sparse row over Z_n: (column, value != 0), sorted by column. Each relation touches at
// most three generators, and a knot diagram's or a surface's relations are nearly planar,
// so the elimination below fills in little: thousands of crossings take milliseconds where
// a dense elimination would take seconds.
using SparseRow = std::vector<std::pair<uint32_t, uint8_t>>;

// a + k b (mod n), dropping zeros.
SparseRow add_scaled(const SparseRow& a, const SparseRow& b, int k, int n) {
  SparseRow out;
  out.reserve(a.size() + b.size());
  size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    if (j == b.size() || (i < a.size() && a[i].first < b[j].first)) {
      out.push_back(a[i++]);
    } else if (i == a.size() || b[j].first < a[i].first) {
      out.emplace_back(b[j].first, uint8_t(k * b[j].second % n));
      ++j;
    } else {
      const int v = (a[i].second + k * b[j].second) % n;
      if (v) out.emplace_back(a[i].first, uint8_t(v));
      ++i, ++j;
    }
  }
  return out;
}

}  // namespace

FoxColourings fox_colourings(const std::vector<FoxRelation>& relations, size_t generators, int n,
                             const std::vector<uint32_t>& part) {
  assert(n >= 3 && n <= 251 && "fox_colourings: the modulus must be a small prime");
  FoxColourings f;
  f.n = n;
  std::vector<FoxRelation> rels = relations;
  for (const FoxRelation& r : rels)
    if (r.over >= generators || r.back >= generators || r.front >= generators) {
      assert(false && "fox_colourings: a relation names a generator out of range");
      return f;
    }
  size_t unknowns = 0;
  const std::vector<uint32_t> generator = merge_trivial_relations(&rels, generators, n % 2 == 1, &unknowns);
  std::vector<int> inverse(size_t(n), 0);
  for (int a = 1; a < n; ++a)
    for (int x = 1; x < n; ++x)
      if (a * x % n == 1) inverse[size_t(a)] = x;
  // Row echelon form, column by column: the rows are kept in buckets by their leading
  // column; at column c the shortest row of its bucket becomes the pivot (little fill-in)
  // and clears c from the others, whose leading column then moves right.
  std::vector<SparseRow> rows;
  rows.reserve(rels.size());
  for (const FoxRelation& r : rels) {
    const uint32_t cols[3] = {r.over, r.back, r.front};
    const int coef[3] = {2, n - 1, n - 1};
    SparseRow row;
    for (int t = 0; t < 3; ++t) {
      bool merged = false;
      for (auto& e : row)
        if (e.first == cols[t]) e.second = uint8_t((e.second + coef[t]) % n), merged = true;
      if (!merged) row.emplace_back(cols[t], uint8_t(coef[t]));
    }
    std::sort(row.begin(), row.end());
    row.erase(std::remove_if(row.begin(), row.end(), [](const auto& e) { return e.second == 0; }), row.end());
    if (!row.empty()) rows.push_back(std::move(row));
  }
  std::vector<std::vector<uint32_t>> by_lead(unknowns);
  for (uint32_t i = 0; i < rows.size(); ++i) by_lead[rows[i].front().first].push_back(i);
  std::vector<int32_t> pivot_of(unknowns, -1);  // the pivot row of each column, normalised to 1
  size_t rank = 0;
  for (size_t c = 0; c < unknowns; ++c) {
    std::vector<uint32_t>& bucket = by_lead[c];
    if (bucket.empty()) continue;
    size_t best = 0;
    for (size_t i = 1; i < bucket.size(); ++i)
      if (rows[bucket[i]].size() < rows[bucket[best]].size()) best = i;
    const uint32_t p = bucket[best];
    const int iv = inverse[rows[p].front().second];
    for (auto& e : rows[p]) e.second = uint8_t(e.second * iv % n);
    for (uint32_t q : bucket) {
      if (q == p) continue;
      rows[q] = add_scaled(rows[q], rows[p], n - rows[q].front().second, n);
      if (!rows[q].empty()) by_lead[rows[q].front().first].push_back(q);
    }
    std::vector<uint32_t>().swap(bucket);
    pivot_of[c] = int32_t(p);
    ++rank;
  }
  f.dimension = int(unknowns - rank);
  f.count = 1;
  for (int i = 0; i < f.dimension; ++i)
    f.count = f.count > ULLONG_MAX / unsigned(n) ? ULLONG_MAX : f.count * unsigned(n);
  // A basis vector of the null space per free column (it 1, the other free ones 0, the
  // pivots by back substitution); the first not constant on some part. If every basis
  // vector is constant on each part, so is every colouring.
  const bool one_part = part.size() != generators;
  auto varies_on_a_part = [&](const std::vector<int>& c) {
    if (one_part) return std::any_of(c.begin(), c.end(), [&](int v) { return v != c[0]; });
    std::vector<int> seen(generators, -1);  // by part: the first colour met
    for (size_t i = 0; i < generators; ++i) {
      const uint32_t p = part[i] < generators ? part[i] : 0;
      if (seen[p] < 0) seen[p] = c[i];
      else if (seen[p] != c[i]) return true;
    }
    return false;
  };
  for (size_t free = 0; free < unknowns && f.example.empty(); ++free) {
    if (pivot_of[free] >= 0) continue;
    std::vector<int> x(unknowns, 0);
    x[free] = 1;
    for (size_t c = unknowns; c-- > 0;) {
      if (pivot_of[c] < 0) continue;
      int sum = 0;
      const SparseRow& row = rows[size_t(pivot_of[c])];
      for (size_t k = 1; k < row.size(); ++k) sum = (sum + row[k].second * x[row[k].first]) % n;
      x[c] = (n - sum) % n;
    }
    std::vector<int> c(generators);
    for (size_t i = 0; i < generators; ++i) c[i] = x[generator[i]];
    if (varies_on_a_part(c)) f.example = std::move(c);
  }
  return f;
}

std::vector<FoxColourings> fox_colourings_3_5_7(const std::vector<FoxRelation>& relations, size_t generators,
                                                const std::vector<uint32_t>& part) {
  std::vector<FoxColourings> out;
  for (int n : {3, 5, 7}) out.push_back(fox_colourings(relations, generators, n, part));
  return out;
}

const FoxColourings* first_nontrivial(const std::vector<FoxColourings>& colourings) {
  for (const FoxColourings& f : colourings)
    if (!f.example.empty()) return &f;
  return nullptr;
}

std::string colourings_summary(const std::vector<FoxColourings>& colourings) {
  std::string out;
  for (const FoxColourings& f : colourings) {
    if (!out.empty()) out += ", ";
    out += std::to_string(f.n) + "-colourings " + std::to_string(f.count);
    if (f.dimension > 1) out += " (" + std::to_string(f.n) + "^" + std::to_string(f.dimension) + ")";
  }
  return out;
}

glm::vec3 fox_colour(int c, int n) {
  // Evenly spaced hues, saturated enough to tell apart under the lighting.
  const float h = n > 0 ? float(((c % n) + n) % n) / float(n) : 0.f;
  auto ch = [h](float off) {
    const float x = std::fmod(h + off, 1.f) * 6.f;
    return std::clamp(std::abs(x - 3.f) - 1.f, 0.f, 1.f);
  };
  return {0.15f + 0.8f * ch(0.f), 0.15f + 0.8f * ch(2.f / 3.f), 0.15f + 0.8f * ch(1.f / 3.f)};
}

}  // namespace sb::core
