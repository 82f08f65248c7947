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

FoxColourings fox_colourings(const std::vector<FoxRelation>& relations, size_t generators, int n) {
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
  // Entries mod n < 256 in bytes: a row is `unknowns` bytes, the elimination's inner loop
  // runs over them contiguously.
  std::vector<std::vector<uint8_t>> rows;
  rows.reserve(rels.size());
  for (const FoxRelation& r : rels) {
    std::vector<uint8_t> row(unknowns, 0);
    row[r.over] = uint8_t((row[r.over] + 2) % n);
    row[r.back] = uint8_t((row[r.back] + n - 1) % n);
    row[r.front] = uint8_t((row[r.front] + n - 1) % n);
    rows.push_back(std::move(row));
  }
  std::vector<int> inverse(size_t(n), 0);
  for (int a = 1; a < n; ++a)
    for (int x = 1; x < n; ++x)
      if (a * x % n == 1) inverse[size_t(a)] = x;
  // Reduced row echelon form.
  std::vector<size_t> pivot_col;
  size_t r = 0;
  for (size_t c = 0; c < unknowns && r < rows.size(); ++c) {
    size_t p = r;
    while (p < rows.size() && rows[p][c] == 0) ++p;
    if (p == rows.size()) continue;
    std::swap(rows[p], rows[r]);
    const int iv = inverse[rows[r][c]];
    for (uint8_t& v : rows[r]) v = uint8_t(v * iv % n);
    for (size_t q = 0; q < rows.size(); ++q) {
      if (q == r || rows[q][c] == 0) continue;
      const int k = n - rows[q][c];  // rows[q] += k rows[r] clears column c
      uint8_t* dst = rows[q].data();
      const uint8_t* src = rows[r].data();
      for (size_t j = c; j < unknowns; ++j) dst[j] = uint8_t((dst[j] + k * src[j]) % n);
    }
    pivot_col.push_back(c);
    ++r;
  }
  f.dimension = int(unknowns - pivot_col.size());
  f.count = 1;
  for (int i = 0; i < f.dimension; ++i)
    f.count = f.count > ULLONG_MAX / unsigned(n) ? ULLONG_MAX : f.count * unsigned(n);
  // A basis vector of the null space per free column; the first non-constant one.
  std::vector<char> is_pivot(unknowns, 0);
  for (size_t c : pivot_col) is_pivot[c] = 1;
  for (size_t free = 0; free < unknowns && f.example.empty(); ++free) {
    if (is_pivot[free]) continue;
    std::vector<int> x(unknowns, 0);
    x[free] = 1;
    for (size_t i = 0; i < pivot_col.size(); ++i) x[pivot_col[i]] = (n - rows[i][free]) % n;
    if (std::any_of(x.begin(), x.end(), [&](int v) { return v != x[0]; })) {
      f.example.resize(generators);
      for (size_t i = 0; i < generators; ++i) f.example[i] = x[generator[i]];
    }
  }
  return f;
}

std::vector<FoxColourings> fox_colourings_3_5_7(const std::vector<FoxRelation>& relations, size_t generators) {
  std::vector<FoxColourings> out;
  for (int n : {3, 5, 7}) out.push_back(fox_colourings(relations, generators, n));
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
