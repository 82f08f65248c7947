// What an undo step keeps of a part whose topology did not change: the vertex ranges
// that differ, with their values before and after, instead of two whole copies. A drag of
// 100 vertices of a 1M-triangle surface then costs about 100 vertices, not the surface.
// Free functions on plain data; every comparison is bitwise (so -0.0 and 0.0 differ,
// and a NaN equals itself), because undo must give back the same bits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <core/geometry.h>

namespace sb::app {

struct PartDiff {
  uint64_t id = 0;
  bool surface = false;
  // [begin, end) vertex ranges, flattened (begin0, end0, begin1, ...), ascending, disjoint.
  std::vector<uint32_t> ranges;
  // Per vertex of the ranges, in range order, per array: positions, then (surfaces with
  // tangents of #V each) tangent_u, then tangent_v. arrays says how many.
  uint32_t arrays = 1;
  std::vector<glm::dvec4> before, after;
  // Curves: arc_length by its own ranges (it is cumulative: a moved point changes every
  // arc length after it, while the positions change at the point only).
  std::vector<uint32_t> arc_ranges;
  std::vector<double> arc_before, arc_after;
  size_t vertices() const;  // in the ranges
  size_t bytes() const;     // what this diff holds
};

// The diff from before to after when they differ only in positions and tangents; nullopt
// when anything else differs (counts, triangles, uv, name, flags): keep whole copies then.
// candidates (sorted, each once; may be null): the only vertices that may differ, as the
// edit path recorded them (core::SurfaceVersions::changed_between); the rest is then
// trusted equal and not compared. Null: every vertex and every field is compared.
std::optional<PartDiff> diff_surfaces(const core::Surface& before, const core::Surface& after,
                                      const std::vector<uint32_t>* candidates);
std::optional<PartDiff> diff_curves(const core::Curve& before, const core::Curve& after);

// A copy of now with the diff's before (or after) values written over its ranges; null
// when the diff does not fit now (another vertex count, tangents of another size).
std::shared_ptr<core::Surface> apply_diff(const core::Surface& now, const PartDiff& d, bool before);
std::shared_ptr<core::Curve> apply_diff(const core::Curve& now, const PartDiff& d, bool before);
// The vertices the diff's ranges cover, ascending.
std::vector<uint32_t> diff_vertices(const PartDiff& d);

// The bytes a whole copy of the part holds (its arrays, not the vectors' spare capacity).
size_t geometry_bytes(const core::Surface& s);
size_t geometry_bytes(const core::Curve& c);

}  // namespace sb::app
