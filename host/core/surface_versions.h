// The versions of one surface that differ only in where some vertices are (a drag, a
// physics step): each version is a whole Surface with its index (the ABI hands a mode
// contiguous positions, and a frame in flight keeps the version it shows), but a version
// costs what moved, not the surface's size. Versions live in a few recycled buffers: a
// buffer no frame, undo step or worker holds any more (its last shared_ptr gone) is
// brought up to date by copying only the vertices that moved since the version it holds
// (a log of moves), its tangents re-estimated only next to them, and its BVH refitted
// along the moved leaves' paths only. Nothing of the unmoved surface is copied or
// recomputed, and a buffer's arrays never move, so every pointer a frame hands out stays
// valid while that frame lives.
//
// Threads: [main] for every call; the shared_ptrs handed out may be dropped on any thread
// (a frame freed after the haptic thread let it go, a background worker's job).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "geometry.h"
#include "shadow_index.h"

namespace sb::core {

class SurfaceVersions {
 public:
  SurfaceVersions() = default;
  SurfaceVersions(const SurfaceVersions&) = delete;
  SurfaceVersions& operator=(const SurfaceVersions&) = delete;

  // [main] The next version of current (the version the scene shows now): its vertices
  // moved[i] at p[i] (count of each; a vertex named twice takes its last position), the
  // tangents that depend on them re-estimated (estimate_tangents_near), and its index,
  // refitted, recorded in the index cache (surface_index_for answers it). Null, nothing
  // changed, when an index is past the end. Every vertex when moved is null (p then holds
  // #V positions): a physics step.
  std::shared_ptr<const Surface> next(const std::shared_ptr<const Surface>& current, const uint32_t* moved,
                                      const glm::dvec4* p, size_t count);

  // [main, tests and the bench] What the versions cost so far.
  struct Counts {
    size_t versions = 0;     // made by next()
    size_t recycled = 0;     // of those, in a buffer brought up to date by the moves since
    size_t full_copies = 0;  // in a buffer copied whole (a new buffer, or another lineage)
    size_t buffers = 0;      // buffers this object keeps now
  };
  Counts counts() const;

  // At most this many buffers are kept; when every one is held (a long undo history of
  // drags, a slow worker) a version gets a buffer of its own, freed with it.
  static constexpr size_t kMaxBuffers = 4;

  // [main] As next(), but the moved vertices' tangents are given (tangent_u[i] and
  // tangent_v[i] for moved[i]) and no other tangent changes: an undo putting back the
  // exact bits a step took away. Null, nothing changed, when next() would refuse or the
  // surface has no tangents of #V each.
  std::shared_ptr<const Surface> next_exact(const std::shared_ptr<const Surface>& current, const uint32_t* moved,
                                            const glm::dvec4* p, const glm::dvec4* tangent_u,
                                            const glm::dvec4* tangent_v, size_t count);

  // [main] Names the version next() made last, and the version it was made from, by the
  // caller's numbers (the scene's part versions), so that changed_between can answer in
  // them. A version left unnamed (0) breaks the chain there.
  void name_last(uint64_t from, uint64_t to);
  // [main] The vertices whose position or tangents differ between the versions named from
  // and to (from the older), sorted, each once, in *out: what a renderer holding version
  // from must send, or an undo step must keep. False when the log cannot tell (a name it
  // never had or has dropped, a change through another path between, a move of every
  // vertex): the caller then sends or compares everything. from == to: true, none.
  bool changed_between(uint64_t from, uint64_t to, std::vector<uint32_t>* out) const;

 private:
  struct Buffer;
  struct Move {
    uint64_t seq = 0;                // the version it made
    bool all = false;                // every vertex (then the lists are empty)
    std::vector<uint32_t> moved;     // positions changed
    std::vector<uint32_t> retangent; // tangents changed
    uint64_t from_name = 0, name = 0; // the caller's numbers for the version before and this one
  };
  // A free buffer, the one that needs least catching up, or a new one.
  std::shared_ptr<Buffer> pick();
  // Brings b to the version current shows (seq_): Done with the vertices that moved since
  // in dirty_, DoneAll after copying every position and tangent (every vertex moved
  // since), Stale when it must be copied whole.
  enum class CatchUpResult { Done, DoneAll, Stale };
  // overwrite_all: the next version writes every vertex (nothing needs catching up).
  CatchUpResult catch_up(Buffer& b, const Surface& current, bool overwrite_all);
  void copy_whole(Buffer& b, const Surface& current, const SurfaceIndex& index);

  std::vector<std::shared_ptr<Buffer>> buffers_;
  std::deque<Move> log_;                 // the moves of this lineage, oldest first (bounded)
  std::weak_ptr<const Surface> latest_;  // the version next() made last
  uint64_t seq_ = 0;                     // its number
  uint64_t lineage_ = 0;                 // the first version of this lineage
  std::shared_ptr<const BvhLinks> links_;
  std::shared_ptr<const VertexTriangles> vertex_triangles_;
  // Scratch, kept between versions (no allocation once grown).
  std::vector<uint32_t> dirty_, changed_;
  std::vector<uint32_t> every_;  // 0 .. #V-1, for a move of every vertex
  std::vector<uint8_t> mark_;
  Counts counts_;
  static constexpr size_t kMaxLog = 64;
};

}  // namespace sb::core
