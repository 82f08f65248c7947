// Signature of a knot or link diagram by the Gordon-Litherland formula: the Goeritz matrix
// of a checkerboard surface, corrected by the crossings where the link's orientation does
// not match the surface's (C. McA. Gordon, R. A. Litherland, "On the signature of a link",
// Invent. Math. 47, 1978). Exact: the matrix signature by symmetric elimination over the
// rationals (Regina's GMP-backed regina::Rational), never by floating-point eigenvalues.
//
// Why not a Seifert matrix: Seifert's algorithm needs the Seifert circles' nesting and a
// basis of the surface's first homology; the Goeritz matrix needs only the faces, which the
// PD code's counterclockwise slot order gives directly, and its size is half the faces.
#include <algorithm>

#include <maths/rational.h>

#include "core/knots/knot_diagram.h"

namespace sb::core::knots {

int symmetric_signature(const std::vector<std::vector<long long>>& m) {
  const size_t n = m.size();
  std::vector<std::vector<regina::Rational>> a(n, std::vector<regina::Rational>(n));
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j) a[i][j] = regina::Rational(static_cast<long>(m[i][j]));
  std::vector<bool> gone(n, false);
  int sig = 0;
  const regina::Rational& zero = regina::Rational::zero;
  for (;;) {
    // Sylvester's law of inertia: each congruence step splits off a 1x1 pivot (its sign) or
    // a 2x2 block [[0, a], [a, 0]] (signature 0) and leaves the Schur complement.
    size_t k = n;
    for (size_t i = 0; i < n && k == n; ++i)
      if (!gone[i] && a[i][i] != zero) k = i;
    if (k < n) {
      sig += a[k][k] > zero ? 1 : -1;
      gone[k] = true;
      for (size_t i = 0; i < n; ++i) {
        if (gone[i] || a[i][k] == zero) continue;
        const regina::Rational f = a[i][k] / a[k][k];
        for (size_t j = 0; j < n; ++j)
          if (!gone[j]) a[i][j] -= f * a[k][j];
      }
      continue;
    }
    size_t p = n, q = n;
    for (size_t i = 0; i < n && p == n; ++i)
      for (size_t j = i + 1; j < n && !gone[i]; ++j)
        if (!gone[j] && a[i][j] != zero) {
          p = i, q = j;
          break;
        }
    if (p == n) return sig;  // what is left is zero
    gone[p] = gone[q] = true;
    const regina::Rational inv = regina::Rational(1L) / a[p][q];
    std::vector<std::vector<regina::Rational>> b = a;
    for (size_t r = 0; r < n; ++r) {
      if (gone[r]) continue;
      for (size_t s = 0; s < n; ++s)
        if (!gone[s]) b[r][s] -= (a[r][p] * a[q][s] + a[r][q] * a[p][s]) * inv;
    }
    a = std::move(b);
  }
}

std::optional<int> signature(const KnotDiagram& d) {
  const size_t n = d.pd_tuples.size();
  if (n == 0) return 0;
  if (d.crossings.size() != n) return std::nullopt;
  // Slot (x, i) is dart 4x + i; other[] is the slot at the edge's other end.
  std::vector<int> other(4 * n, -1);
  std::vector<int> label_slot;
  {
    int max_label = 0;
    for (const auto& t : d.pd_tuples)
      for (int e : t) max_label = std::max(max_label, e);
    if (max_label < 1) return std::nullopt;
    label_slot.assign(static_cast<size_t>(max_label) + 1, -1);
    for (size_t s = 0; s < 4 * n; ++s) {
      const int e = d.pd_tuples[s / 4][s % 4];
      if (e < 1) return std::nullopt;
      int& seen = label_slot[static_cast<size_t>(e)];
      if (seen < 0) {
        seen = static_cast<int>(s);
      } else {
        if (other[static_cast<size_t>(seen)] >= 0) return std::nullopt;  // a label used three times
        other[static_cast<size_t>(seen)] = static_cast<int>(s);
        other[s] = seen;
      }
    }
    for (size_t s = 0; s < 4 * n; ++s)
      if (other[s] < 0) return std::nullopt;
  }
  // Faces: the cycles of "along the edge, then the next slot counterclockwise". The face of
  // dart (y, k + 1) fills corner k of crossing y (between slots k and k + 1).
  std::vector<int> face(4 * n, -1);
  int faces = 0;
  for (size_t s0 = 0; s0 < 4 * n; ++s0) {
    if (face[s0] >= 0) continue;
    for (size_t s = s0; face[s] < 0;) {
      face[s] = faces;
      const size_t o = static_cast<size_t>(other[s]);
      s = 4 * (o / 4) + (o % 4 + 1) % 4;
    }
    ++faces;
  }
  if (static_cast<size_t>(faces) != n + 2) return std::nullopt;  // a split diagram (or not planar)
  auto corner_face = [&](size_t x, int k) { return face[4 * x + static_cast<size_t>((k + 1) % 4)]; };
  // Checkerboard colouring: the corners on either side of a strand differ.
  std::vector<int> colour(static_cast<size_t>(faces), -1);
  colour[static_cast<size_t>(corner_face(0, 0))] = 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t x = 0; x < n; ++x)
      for (int k = 0; k < 4; ++k) {
        const int f = corner_face(x, k), g = corner_face(x, k + 1);
        int &cf = colour[static_cast<size_t>(f)], &cg = colour[static_cast<size_t>(g)];
        if (cf >= 0 && cg < 0) cg = 1 - cf, changed = true;
        if (cg >= 0 && cf < 0) cf = 1 - cg, changed = true;
        if (cf >= 0 && cg >= 0 && cf == cg) return std::nullopt;
      }
  }
  std::vector<int> white_index(static_cast<size_t>(faces), -1);
  int whites = 0;
  for (int f = 0; f < faces; ++f)
    if (colour[static_cast<size_t>(f)] == 0) white_index[static_cast<size_t>(f)] = whites++;
  // Per crossing: eta = +1 when the white corners follow the under-strand counterclockwise
  // (corners 0 and 2: slots 0 and 2 are the under-strand's; this sign makes the right
  // trefoil's signature -2, the convention of sign(V + V^T)), and the oriented smoothing
  // joins corners 1 and 3 at a positive crossing (over-strand from slot 3 to slot 1), 0 and
  // 2 at a negative one. Type II: it joins the black corners, where the white surface's
  // orientation disagrees with the link's.
  std::vector<std::vector<long long>> g(static_cast<size_t>(whites), std::vector<long long>(static_cast<size_t>(whites), 0));
  int mu = 0;
  for (size_t x = 0; x < n; ++x) {
    const int w = colour[static_cast<size_t>(corner_face(x, 0))] == 0 ? 0 : 1;  // white corners w and w + 2
    const int eta = w == 0 ? 1 : -1;
    const int joined = d.crossings[x].sign > 0 ? 1 : 0;
    if (joined != w) mu += eta;
    const size_t f = static_cast<size_t>(white_index[static_cast<size_t>(corner_face(x, w))]);
    const size_t h = static_cast<size_t>(white_index[static_cast<size_t>(corner_face(x, w + 2))]);
    if (f == h) continue;
    g[f][h] -= eta, g[h][f] -= eta, g[f][f] += eta, g[h][h] += eta;
  }
  g.pop_back();  // the rows sum to zero: any one white face's row and column go
  for (auto& row : g) row.pop_back();
  return symmetric_signature(g) - mu;
}

}  // namespace sb::core::knots
