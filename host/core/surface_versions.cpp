#include "surface_versions.h"

#include <algorithm>
#include <cstring>
#include <numeric>

#include "geometry_ops.h"

namespace sb::core {

struct SurfaceVersions::Buffer {
  Surface surface;
  SurfaceIndex index;
  size_t boxf_floats = 0;  // index.bvh.boxf's length (its own array, never shared)
  RefitScratch scratch;
  uint64_t seq = 0;           // the version it holds; 0: none yet
  std::atomic<int> holds{0};  // shared_ptrs handed out and alive (the surface and its index)
};

namespace {
// A shared_ptr to part of buffer b that, when the last copy goes (on any thread), says so
// to the buffer instead of freeing anything; it keeps b alive meanwhile.
template <class B, class T>
std::shared_ptr<const T> hand_out(const std::shared_ptr<B>& b, const T* what) {
  b->holds.fetch_add(1, std::memory_order_relaxed);
  return std::shared_ptr<const T>(what, [keep = b](const T*) mutable {
    keep->holds.fetch_sub(1, std::memory_order_release);
    keep.reset();
  });
}
}  // namespace

SurfaceVersions::Counts SurfaceVersions::counts() const {
  Counts c = counts_;
  c.buffers = buffers_.size();
  return c;
}

std::shared_ptr<SurfaceVersions::Buffer> SurfaceVersions::pick() {
  std::shared_ptr<Buffer> best;
  for (const auto& b : buffers_)
    if (b->holds.load(std::memory_order_acquire) == 0 && (!best || b->seq > best->seq)) best = b;
  if (best) return best;
  if (buffers_.size() >= kMaxBuffers) {
    // Every buffer is held: forget the oldest (it lives on until its holders let go).
    auto oldest = std::min_element(buffers_.begin(), buffers_.end(),
                                   [](const auto& a, const auto& b) { return a->seq < b->seq; });
    buffers_.erase(oldest);
  }
  buffers_.push_back(std::make_shared<Buffer>());
  return buffers_.back();
}

SurfaceVersions::CatchUpResult SurfaceVersions::catch_up(Buffer& b, const Surface& current, bool overwrite_all) {
  dirty_.clear();
  if (b.seq == 0 || b.seq < lineage_) return CatchUpResult::Stale;
  if (b.surface.positions.size() != current.positions.size() ||
      b.surface.tangent_u.size() != current.tangent_u.size() || b.surface.tangent_v.size() != current.tangent_v.size())
    return CatchUpResult::Stale;
  // The next version writes every position and tangent: what the buffer missed needs no
  // copy (within a lineage only positions and tangents ever differ).
  if (overwrite_all) return CatchUpResult::DoneAll;
  if (b.seq == seq_) return CatchUpResult::Done;
  if (log_.empty() || log_.front().seq > b.seq + 1) return CatchUpResult::Stale;  // the log has lost moves it missed
  bool all = false;
  for (const Move& m : log_) {
    if (m.seq <= b.seq) continue;
    if (m.all) {
      all = true;
      break;
    }
    for (uint32_t v : m.moved) b.surface.positions[v] = current.positions[v];
    for (uint32_t v : m.retangent) b.surface.tangent_u[v] = current.tangent_u[v], b.surface.tangent_v[v] = current.tangent_v[v];
    dirty_.insert(dirty_.end(), m.moved.begin(), m.moved.end());
  }
  if (!all) return CatchUpResult::Done;
  std::copy(current.positions.begin(), current.positions.end(), b.surface.positions.begin());
  std::copy(current.tangent_u.begin(), current.tangent_u.end(), b.surface.tangent_u.begin());
  std::copy(current.tangent_v.begin(), current.tangent_v.end(), b.surface.tangent_v.begin());
  dirty_.clear();
  return CatchUpResult::DoneAll;
}

void SurfaceVersions::copy_whole(Buffer& b, const Surface& current, const SurfaceIndex& index) {
  b.surface = current;  // the vectors keep their storage when it is large enough
  Bvh4& to = b.index.bvh;
  const Bvh4& from = index.bvh;
  to.nodes = from.nodes;
  to.order = from.order;
  to.depth = from.depth;
  to.leaf_vertices = from.leaf_vertices;  // never a previous lineage's: its triangles may differ
  const size_t floats = 8 * std::max<size_t>(1, from.nodes.size());
  if (b.boxf_floats < floats || !to.boxf) to.boxf.reset(new float[floats]), b.boxf_floats = floats;
  if (!from.nodes.empty()) std::memcpy(to.boxf.get(), from.boxf.get(), sizeof(float) * 8 * from.nodes.size());
  b.index.neighbors = index.neighbors;
  b.index.build_ms_bvh = index.build_ms_bvh;
  b.index.build_ms_adjacency = index.build_ms_adjacency;
  b.index.build_ms_total = index.build_ms_total;
  b.scratch.mark.clear();
  ++counts_.full_copies;
}

std::shared_ptr<const Surface> SurfaceVersions::next(const std::shared_ptr<const Surface>& current,
                                                     const uint32_t* moved, const glm::dvec4* p, size_t count) {
  if (!current || !p) return nullptr;
  const size_t nv = current->positions.size();
  if (!moved && count != nv) return nullptr;
  if (moved)
    for (size_t i = 0; i < count; ++i)
      if (moved[i] >= nv) return nullptr;
  const std::shared_ptr<const SurfaceIndex> index = surface_index_for(current);
  if (!index || index->bvh.order.size() != current->triangles.size()) return nullptr;
  // Another lineage when current is not the version made last (an undo, a rebuild, a
  // change through another path): every buffer is then copied whole once.
  const auto latest = latest_.lock();
  if (!latest || latest.owner_before(current) || current.owner_before(latest)) {
    lineage_ = ++seq_;
    log_.clear();
    links_ = index->links ? index->links : bvh_links(index->bvh);
    vertex_triangles_ = index->vertex_triangles ? index->vertex_triangles : vertex_triangle_lists(*current);
  }
  const std::shared_ptr<Buffer> b = pick();
  const CatchUpResult caught = catch_up(*b, *current, !moved);
  if (caught == CatchUpResult::Stale) copy_whole(*b, *current, *index);
  else ++counts_.recycled;
  b->index.links = links_;
  b->index.vertex_triangles = vertex_triangles_;

  // The log's oldest entry, when it is about to be dropped, lends its lists' storage to the
  // new one: a steady stream of drags allocates nothing once the lists have grown.
  Move m;
  if (log_.size() >= kMaxLog) {
    m = std::move(log_.front());
    log_.pop_front();
  }
  m.seq = seq_ + 1;
  m.all = !moved;
  m.moved.clear(), m.retangent.clear();
  Surface& s = b->surface;
  if (moved) {
    for (size_t i = 0; i < count; ++i) s.positions[moved[i]] = p[i];
    m.moved.assign(moved, moved + count);
    estimate_tangents_near(s, vertex_triangles_->offsets, vertex_triangles_->tris, moved, count, &changed_, &mark_);
    m.retangent.assign(changed_.begin(), changed_.end());
    dirty_.insert(dirty_.end(), moved, moved + count);
  } else {
    std::copy(p, p + nv, s.positions.begin());
    every_.resize(nv);
    if (every_.size() && every_.back() != nv - 1) std::iota(every_.begin(), every_.end(), 0u);
    estimate_tangents_near(s, vertex_triangles_->offsets, vertex_triangles_->tris, every_.data(), nv, &changed_,
                           &mark_);
  }
  // The index: the moved vertices' leaves and their paths, or every node after a change
  // of every vertex.
  if (!moved || caught == CatchUpResult::DoneAll) refit_surface_index(b->index, s);
  else refit_surface_index_partial(b->index, s, *links_, *vertex_triangles_, dirty_.data(), dirty_.size(), b->scratch);

  b->seq = m.seq;
  seq_ = m.seq;
  log_.push_back(std::move(m));
  while (log_.size() > kMaxLog) log_.pop_front();
  ++counts_.versions;
  std::shared_ptr<const Surface> out = hand_out(b, &b->surface);
  adopt_surface_index(out, hand_out(b, &b->index));
  latest_ = out;
  return out;
}

std::shared_ptr<const Surface> SurfaceVersions::next_exact(const std::shared_ptr<const Surface>& current,
                                                           const uint32_t* moved, const glm::dvec4* p,
                                                           const glm::dvec4* tangent_u, const glm::dvec4* tangent_v,
                                                           size_t count) {
  if (!current || !moved || !tangent_u || !tangent_v) return nullptr;
  const size_t nv = current->positions.size();
  if (current->tangent_u.size() != nv || current->tangent_v.size() != nv) return nullptr;
  std::shared_ptr<const Surface> out = next(current, moved, p, count);
  if (!out) return out;
  // The buffer next() just wrote (no one else has seen it yet): the tangents it estimated
  // go back to current's, then the given ones go in. Only those changed from current,
  // so the log names only them (a buffer catching up copies what changed).
  Buffer* b = nullptr;
  for (const auto& x : buffers_)
    if (&x->surface == out.get()) b = x.get();
  if (!b) return nullptr;  // cannot happen: next() made it in one of them
  Move& m = log_.back();
  for (uint32_t v : m.retangent) b->surface.tangent_u[v] = current->tangent_u[v], b->surface.tangent_v[v] = current->tangent_v[v];
  for (size_t i = 0; i < count; ++i) b->surface.tangent_u[moved[i]] = tangent_u[i], b->surface.tangent_v[moved[i]] = tangent_v[i];
  m.retangent.assign(moved, moved + count);
  return out;
}

void SurfaceVersions::name_last(uint64_t from, uint64_t to) {
  if (log_.empty() || log_.back().seq != seq_) return;
  log_.back().from_name = from;
  log_.back().name = to;
}

bool SurfaceVersions::changed_between(uint64_t from, uint64_t to, std::vector<uint32_t>* out) const {
  out->clear();
  if (from == to) return true;
  if (from == 0 || to == 0) return false;
  size_t k = 0;
  while (k < log_.size() && log_[k].from_name != from) ++k;
  // Each move must start where the one before it ended, up to the one named to.
  for (uint64_t at = from; k < log_.size(); ++k) {
    const Move& m = log_[k];
    if (m.from_name != at || m.all) return false;
    out->insert(out->end(), m.moved.begin(), m.moved.end());
    out->insert(out->end(), m.retangent.begin(), m.retangent.end());
    at = m.name;
    if (at == to) {
      std::sort(out->begin(), out->end());
      out->erase(std::unique(out->begin(), out->end()), out->end());
      return true;
    }
  }
  out->clear();
  return false;
}

}  // namespace sb::core
