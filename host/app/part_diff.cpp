#include "part_diff.h"

#include <algorithm>
#include <cstring>

namespace sb::app {

namespace {

template <class T>
bool same_bits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// The indices at which a and b differ, bitwise; whole blocks are compared first, so an
// unchanged stretch costs one memcmp per block.
template <class Differs, class BlockSame>
void changed_indices(size_t n, Differs&& differs, BlockSame&& block_same, std::vector<uint32_t>* out) {
  constexpr size_t kBlock = 64;
  for (size_t b = 0; b < n; b += kBlock) {
    const size_t e = std::min(n, b + kBlock);
    if (block_same(b, e - b)) continue;
    for (size_t v = b; v < e; ++v)
      if (differs(v)) out->push_back(uint32_t(v));
  }
}

// Sorted indices -> [begin, end) runs of consecutive ones, flattened.
std::vector<uint32_t> runs(const std::vector<uint32_t>& idx) {
  std::vector<uint32_t> r;
  for (size_t i = 0; i < idx.size();) {
    size_t j = i + 1;
    while (j < idx.size() && idx[j] == idx[j - 1] + 1) ++j;
    r.push_back(idx[i]);
    r.push_back(idx[j - 1] + 1);
    i = j;
  }
  return r;
}

template <class T>
void gather(const std::vector<T>& from, const std::vector<uint32_t>& ranges, std::vector<T>* to) {
  for (size_t k = 0; k < ranges.size(); k += 2) to->insert(to->end(), from.begin() + ranges[k], from.begin() + ranges[k + 1]);
}

// Writes values (in range order, from *at on) over the ranges of to; false when a range
// is past its end.
template <class T>
bool scatter(const std::vector<T>& values, size_t* at, const std::vector<uint32_t>& ranges, std::vector<T>* to) {
  for (size_t k = 0; k < ranges.size(); k += 2) {
    const size_t n = ranges[k + 1] - ranges[k];
    if (ranges[k + 1] > to->size() || *at + n > values.size()) return false;
    std::copy(values.begin() + long(*at), values.begin() + long(*at + n), to->begin() + ranges[k]);
    *at += n;
  }
  return true;
}

size_t range_length(const std::vector<uint32_t>& ranges) {
  size_t n = 0;
  for (size_t k = 0; k < ranges.size(); k += 2) n += ranges[k + 1] - ranges[k];
  return n;
}

}  // namespace

size_t PartDiff::vertices() const { return range_length(ranges); }

size_t PartDiff::bytes() const {
  return sizeof(PartDiff) + (ranges.size() + arc_ranges.size()) * sizeof(uint32_t) +
         (before.size() + after.size()) * sizeof(glm::dvec4) + (arc_before.size() + arc_after.size()) * sizeof(double);
}

std::optional<PartDiff> diff_surfaces(const core::Surface& before, const core::Surface& after,
                                      const std::vector<uint32_t>* candidates) {
  const size_t nv = before.positions.size();
  if (after.positions.size() != nv) return std::nullopt;
  auto full_tangents = [nv](const core::Surface& s) { return s.tangent_u.size() == nv && s.tangent_v.size() == nv; };
  const bool tangents = full_tangents(before);
  if (full_tangents(after) != tangents) return std::nullopt;
  if (!candidates) {
    const bool same = before.name == after.name && before.source_dim == after.source_dim &&
                      before.grid_u == after.grid_u && before.grid_v == after.grid_v && before.wrap_u == after.wrap_u &&
                      before.wrap_v == after.wrap_v && before.closed == after.closed &&
                      before.orientable == after.orientable && before.embedded == after.embedded &&
                      before.euler_characteristic == after.euler_characteristic && same_bits(before.uv, after.uv) &&
                      same_bits(before.triangles, after.triangles) &&
                      (tangents || (same_bits(before.tangent_u, after.tangent_u) && same_bits(before.tangent_v, after.tangent_v)));
    if (!same) return std::nullopt;
  }
  auto differs = [&](size_t v) {
    return !same_bits(before.positions[v], after.positions[v]) ||
           (tangents && (!same_bits(before.tangent_u[v], after.tangent_u[v]) ||
                         !same_bits(before.tangent_v[v], after.tangent_v[v])));
  };
  std::vector<uint32_t> changed;
  if (candidates) {
    for (uint32_t v : *candidates)
      if (v < nv && differs(v)) changed.push_back(v);
  } else {
    auto block_same = [&](size_t b, size_t n) {
      const size_t bytes = n * sizeof(glm::dvec4);
      return std::memcmp(&before.positions[b], &after.positions[b], bytes) == 0 &&
             (!tangents || (std::memcmp(&before.tangent_u[b], &after.tangent_u[b], bytes) == 0 &&
                            std::memcmp(&before.tangent_v[b], &after.tangent_v[b], bytes) == 0));
    };
    changed_indices(nv, differs, block_same, &changed);
  }
  PartDiff d;
  d.surface = true;
  d.ranges = runs(changed);
  d.arrays = tangents ? 3 : 1;
  const size_t n = changed.size() * d.arrays;
  d.before.reserve(n), d.after.reserve(n);
  gather(before.positions, d.ranges, &d.before), gather(after.positions, d.ranges, &d.after);
  if (tangents) {
    gather(before.tangent_u, d.ranges, &d.before), gather(after.tangent_u, d.ranges, &d.after);
    gather(before.tangent_v, d.ranges, &d.before), gather(after.tangent_v, d.ranges, &d.after);
  }
  return d;
}

std::optional<PartDiff> diff_curves(const core::Curve& before, const core::Curve& after) {
  const size_t np = before.positions.size();
  if (after.positions.size() != np || before.name != after.name || before.source_dim != after.source_dim ||
      before.closed != after.closed || before.arc_length.size() != after.arc_length.size())
    return std::nullopt;
  std::vector<uint32_t> moved, arc;
  changed_indices(
      np, [&](size_t v) { return !same_bits(before.positions[v], after.positions[v]); },
      [&](size_t b, size_t n) { return std::memcmp(&before.positions[b], &after.positions[b], n * sizeof(glm::dvec4)) == 0; },
      &moved);
  const size_t na = before.arc_length.size();
  changed_indices(
      na, [&](size_t v) { return !same_bits(before.arc_length[v], after.arc_length[v]); },
      [&](size_t b, size_t n) { return std::memcmp(&before.arc_length[b], &after.arc_length[b], n * sizeof(double)) == 0; },
      &arc);
  PartDiff d;
  d.surface = false;
  d.ranges = runs(moved);
  d.arc_ranges = runs(arc);
  gather(before.positions, d.ranges, &d.before), gather(after.positions, d.ranges, &d.after);
  gather(before.arc_length, d.arc_ranges, &d.arc_before), gather(after.arc_length, d.arc_ranges, &d.arc_after);
  return d;
}

std::shared_ptr<core::Surface> apply_diff(const core::Surface& now, const PartDiff& d, bool before) {
  const size_t nv = now.positions.size();
  if (!d.surface || (d.arrays == 3 && (now.tangent_u.size() != nv || now.tangent_v.size() != nv))) return nullptr;
  auto s = std::make_shared<core::Surface>(now);
  const std::vector<glm::dvec4>& values = before ? d.before : d.after;
  size_t at = 0;
  bool ok = scatter(values, &at, d.ranges, &s->positions);
  if (d.arrays == 3) ok = ok && scatter(values, &at, d.ranges, &s->tangent_u) && scatter(values, &at, d.ranges, &s->tangent_v);
  return ok && at == values.size() ? s : nullptr;
}

std::shared_ptr<core::Curve> apply_diff(const core::Curve& now, const PartDiff& d, bool before) {
  if (d.surface) return nullptr;
  auto c = std::make_shared<core::Curve>(now);
  size_t at = 0, arc_at = 0;
  const bool ok = scatter(before ? d.before : d.after, &at, d.ranges, &c->positions) &&
                  scatter(before ? d.arc_before : d.arc_after, &arc_at, d.arc_ranges, &c->arc_length);
  return ok ? c : nullptr;
}

std::vector<uint32_t> diff_vertices(const PartDiff& d) {
  std::vector<uint32_t> v;
  v.reserve(d.vertices());
  for (size_t k = 0; k < d.ranges.size(); k += 2)
    for (uint32_t i = d.ranges[k]; i < d.ranges[k + 1]; ++i) v.push_back(i);
  return v;
}

size_t geometry_bytes(const core::Surface& s) {
  return sizeof s + s.name.size() +
         (s.positions.size() + s.tangent_u.size() + s.tangent_v.size()) * sizeof(glm::dvec4) +
         s.uv.size() * sizeof(glm::dvec2) + s.triangles.size() * sizeof(glm::u32vec3);
}

size_t geometry_bytes(const core::Curve& c) {
  return sizeof c + c.name.size() + c.positions.size() * sizeof(glm::dvec4) + c.arc_length.size() * sizeof(double);
}

}  // namespace sb::app
