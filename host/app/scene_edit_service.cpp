#include "scene_edit_service.h"

#include <cmath>
#include <cstring>

#include <core/geometry_ops.h>
#include <core/thread_role.h>
#include <loader/instances.h>

namespace sb::app {

namespace {
// The loader's limits on one part, which build's sink enforces too.
constexpr uint32_t kMaxVertices = loader::MAX_SURFACE_VERTICES, kMaxTriangles = loader::MAX_SURFACE_TRIANGLES,
                   kMaxCurvePoints = loader::MAX_CURVE_POINTS;

bool finite(const double* p, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(p[i])) return false;
  return true;
}
}  // namespace

SceneEditService::SceneEditService(SceneModel& scene, std::function<void(const std::string&)> log)
    : scene_(scene), log_(std::move(log)), main_(std::this_thread::get_id()) {
  for (Slot& s : slots_) s.original.resize(SB_GRAB_MAX_VERTICES * 4);  // never allocated later
}

bool SceneEditService::on_main(const char* method) {
  if (core::refuse_on_haptic(method)) return false;  // counted and reported from main
  if (std::this_thread::get_id() != main_) {
    off_main_calls_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  return true;
}

int32_t SceneEditService::refuse(const std::string& method, const std::string& why, int32_t status) {
  ++refused_;
  if (log_) log_("ISceneEdit::" + method + " refused: " + why + "; the scene is unchanged");
  return status;
}

template <class Change>
int32_t SceneEditService::in_step(const char* label, Change&& change) {
  const bool own = !scene_.edit_open();
  if (own) scene_.begin_edit(label);
  const int32_t rc = change();
  if (own) {
    if (rc == SB_OK) scene_.commit_edit();
    else scene_.cancel_edit();
  }
  return rc;
}

uint32_t SceneEditService::item_count() noexcept {
  if (!on_main("ISceneEdit::item_count")) return 0;
  uint32_t n = 0;
  for (const SceneItem& it : scene_.items())
    if (it.visible) n += uint32_t(it.surfaces.size() + it.curves.size());
  return n;
}

uint64_t SceneEditService::item_id_at(uint32_t index) noexcept {
  if (!on_main("ISceneEdit::item_id_at")) return SB_NO_ITEM;
  uint32_t n = 0;
  // The frame's order (SceneModel::publish): per visible item, its surfaces, then its curves.
  for (const SceneItem& it : scene_.items()) {
    if (!it.visible) continue;
    for (const PartMeta& m : it.surface_meta)
      if (n++ == index) return m.id;
    for (const PartMeta& m : it.curve_meta)
      if (n++ == index) return m.id;
  }
  return SB_NO_ITEM;
}

int32_t SceneEditService::item_info(uint64_t id, SbItemInfo* out) noexcept {
  if (!on_main("ISceneEdit::item_info")) return SB_ERR_STATE;
  if (!out) return refuse("item_info", "a null SbItemInfo");
  if (out->struct_size < SB_ITEM_INFO_SIZE_1_1)
    return refuse("item_info", "SbItemInfo of " + std::to_string(out->struct_size) + " bytes", SB_ERR_SIZE);
  PartRef r;
  if (!scene_.find_part(id, &r)) return refuse("item_info", "no item " + std::to_string(id));
  try {
    const SceneItem& it = scene_.items()[r.item];
    const PartMeta& m = r.surface ? it.surface_meta[r.part] : it.curve_meta[r.part];
    SbItemInfo info{};
    info.struct_size = std::min<uint32_t>(out->struct_size, sizeof info);
    info.kind = r.surface ? SB_ITEM_SURFACE : SB_ITEM_CURVE;
    info.id = id;
    info.geometry_version = m.version;
    info.topology_version = m.topology;
    if (r.surface) {
      const core::Surface& s = *it.surfaces[r.part];
      info.dim = s.source_dim, info.vertex_count = uint32_t(s.positions.size());
      info.triangle_count = uint32_t(s.triangles.size());
      name_ = s.name;
    } else {
      const core::Curve& c = *it.curves[r.part];
      info.dim = c.source_dim, info.vertex_count = uint32_t(c.positions.size());
      info.closed_curve = c.closed ? 1 : 0;
      name_ = c.name;
    }
    const bool from_object = it.object || !it.missing_object.empty();
    info.flags = (from_object ? SB_ITEM_FROM_OBJECT : SB_ITEM_ADDED) | (it.edited ? uint32_t(SB_ITEM_EDITED) : 0u);
    info.index = UINT32_MAX;
    for (uint32_t i = 0; i < 1u << 30; ++i) {
      const uint64_t x = item_id_at(i);
      if (x == SB_NO_ITEM) break;
      if (x == id) {
        info.index = i;
        break;
      }
    }
    info.name = name_.c_str();
    std::memcpy(static_cast<void*>(out), &info, info.struct_size);
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
  return SB_OK;
}

int32_t SceneEditService::read_positions(uint64_t id, double* out, uint32_t capacity, uint32_t* vertex_count) noexcept {
  if (!on_main("ISceneEdit::read_positions")) return SB_ERR_STATE;
  PartRef r;
  if (!scene_.find_part(id, &r)) return refuse("read_positions", "no item " + std::to_string(id));
  if (!out && capacity) return refuse("read_positions", "a null buffer of capacity " + std::to_string(capacity));
  const SceneItem& it = scene_.items()[r.item];
  const std::vector<glm::dvec4>& p = r.surface ? it.surfaces[r.part]->positions : it.curves[r.part]->positions;
  if (vertex_count) *vertex_count = uint32_t(p.size());
  const size_t n = std::min<size_t>(capacity, p.size());
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 4; ++k) out[4 * i + k] = p[i][k];
  return SB_OK;
}

int32_t SceneEditService::read_triangles(uint64_t id, uint32_t* out, uint32_t capacity, uint32_t* triangle_count) noexcept {
  if (!on_main("ISceneEdit::read_triangles")) return SB_ERR_STATE;
  PartRef r;
  if (!scene_.find_part(id, &r)) return refuse("read_triangles", "no item " + std::to_string(id));
  if (!r.surface) return refuse("read_triangles", "item " + std::to_string(id) + " is a curve");
  if (!out && capacity) return refuse("read_triangles", "a null buffer of capacity " + std::to_string(capacity));
  const auto& t = scene_.items()[r.item].surfaces[r.part]->triangles;
  if (triangle_count) *triangle_count = uint32_t(t.size());
  const size_t n = std::min<size_t>(capacity, t.size());
  for (size_t i = 0; i < n; ++i) out[3 * i] = t[i].x, out[3 * i + 1] = t[i].y, out[3 * i + 2] = t[i].z;
  return SB_OK;
}

int32_t SceneEditService::begin_edit(const char* label) noexcept {
  if (!on_main("ISceneEdit::begin_edit")) return SB_ERR_STATE;
  try {
    if (!scene_.begin_edit(label ? label : "edit")) return refuse("begin_edit", "a transaction is already open", SB_ERR_STATE);
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
  return SB_OK;
}

int32_t SceneEditService::commit_edit() noexcept {
  if (!on_main("ISceneEdit::commit_edit")) return SB_ERR_STATE;
  try {
    if (!scene_.commit_edit()) return refuse("commit_edit", "no transaction is open", SB_ERR_STATE);
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
  return SB_OK;
}

int32_t SceneEditService::cancel_edit() noexcept {
  if (!on_main("ISceneEdit::cancel_edit")) return SB_ERR_STATE;
  try {
    if (!scene_.cancel_edit()) return refuse("cancel_edit", "no transaction is open", SB_ERR_STATE);
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
  return SB_OK;
}

int32_t SceneEditService::add_curve(const SbCurve* curve, uint64_t* out_id) noexcept {
  if (!on_main("ISceneEdit::add_curve")) return SB_ERR_STATE;
  try {
    core::Curve c;
    std::string why;
    if (curve && curve->struct_size >= SB_CURVE_SIZE_1_0 && curve->point_count > kMaxCurvePoints)
      return refuse("add_curve", std::to_string(curve->point_count) + " points, more than " + std::to_string(kMaxCurvePoints));
    if (!loader::copy_curve(curve, &c, &why)) return refuse("add_curve", why);
    c.arc_length.clear();
    core::compute_arc_length(c);
    if (c.name.rfind("curve ", 0) == 0 && !curve->name) c.name = "sketch";
    auto part = std::make_shared<const core::Curve>(std::move(c));
    return in_step("add curve", [&] {
      const uint64_t id = scene_.add_part(nullptr, part);
      if (out_id) *out_id = id;
      return SB_OK;
    });
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

int32_t SceneEditService::add_surface(const SbSurface* surface, uint64_t* out_id) noexcept {
  if (!on_main("ISceneEdit::add_surface")) return SB_ERR_STATE;
  try {
    if (surface && surface->struct_size >= SB_SURFACE_SIZE_1_0 &&
        (surface->vertex_count > kMaxVertices || surface->triangle_count > kMaxTriangles))
      return refuse("add_surface", "more than " + std::to_string(kMaxVertices) + " vertices or " +
                                       std::to_string(kMaxTriangles) + " triangles");
    core::Surface s;
    std::string why;
    if (!loader::copy_surface(surface, &s, &why)) return refuse("add_surface", why);
    if (s.triangles.empty()) return refuse("add_surface", "no triangles");
    if (s.tangent_u.size() != s.positions.size()) core::estimate_tangents(s);
    auto part = std::make_shared<const core::Surface>(std::move(s));
    return in_step("add surface", [&] {
      const uint64_t id = scene_.add_part(part, nullptr);
      if (out_id) *out_id = id;
      return SB_OK;
    });
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

int32_t SceneEditService::apply_moves(const std::string& method, uint64_t id, const uint32_t* indices, const double* p,
                                      uint32_t count, uint32_t dim, bool all) {
  PartRef r;
  if (!scene_.find_part(id, &r)) return refuse(method, "no item " + std::to_string(id));
  if (dim != 3 && dim != 4) return refuse(method, "dim must be 3 or 4, got " + std::to_string(dim));
  if (!p || (!all && !indices)) return refuse(method, "null positions or indices");
  const SceneItem& it = scene_.items()[r.item];
  const size_t nv = r.surface ? it.surfaces[r.part]->positions.size() : it.curves[r.part]->positions.size();
  if (all && count != nv)
    return refuse(method, std::to_string(count) + " positions for item " + std::to_string(id) + " of " +
                              std::to_string(nv) + " vertices");
  for (uint32_t i = 0; i < count; ++i) {
    if (!all && indices[i] >= nv)
      return refuse(method, "index " + std::to_string(indices[i]) + " past the item's " + std::to_string(nv) + " vertices");
    if (!finite(p + size_t(i) * dim, dim)) return refuse(method, "position " + std::to_string(i) + " is not finite");
  }
  auto put = [&](std::vector<glm::dvec4>& dst) {
    for (uint32_t i = 0; i < count; ++i) {
      const double* q = p + size_t(i) * dim;
      dst[all ? i : indices[i]] = glm::dvec4(q[0], q[1], q[2], dim == 4 ? q[3] : 0.0);
    }
  };
  return in_step("move", [&] {
    if (r.surface) {
      // The positions-only path: only what moved is written (SceneModel::move_surface_vertices).
      std::vector<glm::dvec4> q(count);
      for (uint32_t i = 0; i < count; ++i) {
        const double* x = p + size_t(i) * dim;
        q[i] = glm::dvec4(x[0], x[1], x[2], dim == 4 ? x[3] : 0.0);
      }
      if (!scene_.move_surface_vertices(id, all ? nullptr : indices, q.data(), count)) return SB_ERR_INVALID_ARGUMENT;
    } else {
      auto c = std::make_shared<core::Curve>(*it.curves[r.part]);
      put(c->positions);
      core::compute_arc_length(*c);
      scene_.replace_part(id, nullptr, std::move(c), true);
    }
    return SB_OK;
  });
}

int32_t SceneEditService::replace_positions(uint64_t id, const double* positions, uint32_t vertex_count,
                                            uint32_t dim) noexcept {
  if (!on_main("ISceneEdit::replace_positions")) return SB_ERR_STATE;
  try {
    return apply_moves("replace_positions", id, nullptr, positions, vertex_count, dim, true);
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

int32_t SceneEditService::move_vertices(uint64_t id, const uint32_t* indices, const double* positions, uint32_t count,
                                        uint32_t dim) noexcept {
  if (!on_main("ISceneEdit::move_vertices")) return SB_ERR_STATE;
  try {
    return apply_moves("move_vertices", id, indices, positions, count, dim, false);
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

int32_t SceneEditService::replace_curve(uint64_t id, const SbCurve* curve) noexcept {
  if (!on_main("ISceneEdit::replace_curve")) return SB_ERR_STATE;
  try {
    PartRef r;
    if (!scene_.find_part(id, &r)) return refuse("replace_curve", "no item " + std::to_string(id));
    if (r.surface) return refuse("replace_curve", "item " + std::to_string(id) + " is a surface");
    if (curve && curve->struct_size >= SB_CURVE_SIZE_1_0 && curve->point_count > kMaxCurvePoints)
      return refuse("replace_curve", std::to_string(curve->point_count) + " points, more than " +
                                         std::to_string(kMaxCurvePoints));
    core::Curve c;
    std::string why;
    if (!loader::copy_curve(curve, &c, &why)) return refuse("replace_curve", why);
    const core::Curve& old = *scene_.items()[r.item].curves[r.part];
    if (!curve->name) c.name = old.name;
    c.arc_length.clear();
    core::compute_arc_length(c);
    const bool same = c.positions.size() == old.positions.size() && c.closed == old.closed;
    return in_step("replace curve", [&] {
      scene_.replace_part(id, nullptr, std::make_shared<const core::Curve>(std::move(c)), same);
      return SB_OK;
    });
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

int32_t SceneEditService::replace_surface(uint64_t id, const SbSurface* surface) noexcept {
  if (!on_main("ISceneEdit::replace_surface")) return SB_ERR_STATE;
  try {
    PartRef r;
    if (!scene_.find_part(id, &r)) return refuse("replace_surface", "no item " + std::to_string(id));
    if (!r.surface) return refuse("replace_surface", "item " + std::to_string(id) + " is a curve");
    if (surface && surface->struct_size >= SB_SURFACE_SIZE_1_0 &&
        (surface->vertex_count > kMaxVertices || surface->triangle_count > kMaxTriangles))
      return refuse("replace_surface", "more than " + std::to_string(kMaxVertices) + " vertices or " +
                                           std::to_string(kMaxTriangles) + " triangles");
    core::Surface s;
    std::string why;
    if (!loader::copy_surface(surface, &s, &why)) return refuse("replace_surface", why);
    if (s.triangles.empty()) return refuse("replace_surface", "no triangles");
    const core::Surface& old = *scene_.items()[r.item].surfaces[r.part];
    if (!surface->name) s.name = old.name;
    if (s.tangent_u.size() != s.positions.size()) core::estimate_tangents(s);
    const bool same = s.positions.size() == old.positions.size() && s.triangles == old.triangles;
    return in_step("replace surface", [&] {
      scene_.replace_part(id, std::make_shared<const core::Surface>(std::move(s)), nullptr, same);
      return SB_OK;
    });
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

int32_t SceneEditService::remove_item(uint64_t id) noexcept {
  if (!on_main("ISceneEdit::remove_item")) return SB_ERR_STATE;
  try {
    PartRef r;
    if (!scene_.find_part(id, &r)) return refuse("remove_item", "no item " + std::to_string(id));
    return in_step("remove", [&] { return scene_.remove_part(id) ? SB_OK : SB_ERR_INVALID_ARGUMENT; });
  } catch (...) {
    return SB_ERR_EXCEPTION;
  }
}

// ---- The grab channel ----

SceneEditService::Slot* SceneEditService::slot_of(uint32_t handle) {
  if (handle == 0) return nullptr;
  for (Slot& s : slots_)
    if (s.handle.load(std::memory_order_acquire) == handle) return &s;
  return nullptr;
}

int32_t SceneEditService::grab_begin(uint64_t id, const uint32_t* indices, uint32_t count, uint32_t* out_handle) noexcept {
  if (!indices || !out_handle || count == 0 || count > SB_GRAB_MAX_VERTICES || id == SB_NO_ITEM)
    return SB_ERR_INVALID_ARGUMENT;
  for (Slot& s : slots_) {
    uint32_t expected = kFree;
    if (!s.state.compare_exchange_strong(expected, kClaiming, std::memory_order_acq_rel)) continue;
    s.item = id;
    s.count = count;
    for (uint32_t i = 0; i < count; ++i) s.indices[i] = indices[i];
    s.ended.store(0, std::memory_order_relaxed);
    s.moves.store(0, std::memory_order_relaxed);
    s.applied_version.store(0, std::memory_order_relaxed);
    uint32_t h = next_handle_.fetch_add(1, std::memory_order_relaxed);
    if (h == 0) h = next_handle_.fetch_add(1, std::memory_order_relaxed);
    s.handle.store(h, std::memory_order_release);
    s.state.store(kPending, std::memory_order_release);
    *out_handle = h;
    return SB_OK;
  }
  return SB_ERR_STATE;
}

int32_t SceneEditService::grab_move(uint32_t handle, const double* positions4, uint32_t count) noexcept {
  Slot* s = slot_of(handle);
  if (!s || !positions4) return SB_ERR_INVALID_ARGUMENT;
  const uint32_t st = s->state.load(std::memory_order_acquire);
  if ((st != kPending && st != kLive) || s->ended.load(std::memory_order_acquire)) return SB_ERR_STATE;
  if (count != s->count || !finite(positions4, size_t(count) * 4)) return SB_ERR_INVALID_ARGUMENT;
  // One writer per grab (its mode's tick): a seqlock, so the main thread reads a whole set.
  const uint32_t q = s->seq.load(std::memory_order_relaxed);
  s->seq.store(q + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  for (uint32_t i = 0; i < count * 4; ++i) s->positions[i].store(positions4[i], std::memory_order_relaxed);
  s->seq.store(q + 2, std::memory_order_release);
  s->moves.fetch_add(1, std::memory_order_release);
  return SB_OK;
}

int32_t SceneEditService::grab_end(uint32_t handle, uint32_t cancel) noexcept {
  Slot* s = slot_of(handle);
  if (!s) return SB_ERR_INVALID_ARGUMENT;
  uint32_t expected = 0;
  if (!s->ended.compare_exchange_strong(expected, cancel ? 2u : 1u, std::memory_order_acq_rel)) return SB_ERR_STATE;
  return SB_OK;
}

uint32_t SceneEditService::grab_status(uint32_t handle, uint64_t* applied_version) noexcept {
  Slot* s = slot_of(handle);
  if (!s) {
    if (applied_version) *applied_version = 0;
    return SB_GRAB_FREE;
  }
  if (applied_version) *applied_version = s->applied_version.load(std::memory_order_acquire);
  const uint32_t st = s->state.load(std::memory_order_acquire);
  return st == kClaiming ? SB_GRAB_PENDING : st;
}

void SceneEditService::end_slot(Slot& s) {
  s.handle.store(0, std::memory_order_release);
  s.state.store(kFree, std::memory_order_release);
}

bool SceneEditService::apply_grabs() {
  if (!on_main("ISceneEdit::apply_grabs")) return false;
  if (const uint64_t n = off_main_calls_.load(std::memory_order_relaxed); n != off_main_reported_) {
    off_main_reported_ = n;
    refuse("(main-thread methods)", std::to_string(n) + " calls so far from a thread other than main", SB_ERR_STATE);
  }
  bool applied = false;
  for (Slot& s : slots_) {
    uint32_t st = s.state.load(std::memory_order_acquire);
    if (st == kPending) {
      // Checked here, where the scene is: the item exists and every index is a vertex.
      PartRef r;
      std::string why;
      if (!scene_.find_part(s.item, &r)) {
        why = "no item " + std::to_string(s.item);
      } else {
        const SceneItem& it = scene_.items()[r.item];
        const auto& p = r.surface ? it.surfaces[r.part]->positions : it.curves[r.part]->positions;
        for (uint32_t i = 0; i < s.count && why.empty(); ++i)
          if (s.indices[i] >= p.size()) why = "index " + std::to_string(s.indices[i]) + " past the item's " +
                                                  std::to_string(p.size()) + " vertices";
        if (why.empty())
          for (uint32_t i = 0; i < s.count; ++i)
            for (int k = 0; k < 4; ++k) s.original[4 * i + k] = p[s.indices[i]][k];
      }
      if (!why.empty()) {
        refuse("grab_begin", why);
        s.state.store(kRefused, std::memory_order_release);
        continue;
      }
      s.own_step = !scene_.edit_open();
      if (s.own_step) scene_.begin_edit("drag");
      s.applied_moves = 0;
      s.state.store(kLive, std::memory_order_release);
      st = kLive;
    }
    if (st == kRefused) {
      if (s.ended.load(std::memory_order_acquire)) end_slot(s);
      continue;
    }
    if (st != kLive) continue;
    const uint32_t ended = s.ended.load(std::memory_order_acquire);
    const uint32_t moves = s.moves.load(std::memory_order_acquire);
    double p[SB_GRAB_MAX_VERTICES * 4];
    bool have = false;
    if (ended == 2) {
      std::memcpy(p, s.original.data(), sizeof(double) * 4 * s.count);
      have = true;
    } else if (moves != s.applied_moves) {
      for (int tries = 0; tries < 1000 && !have; ++tries) {
        const uint32_t q0 = s.seq.load(std::memory_order_acquire);
        if (q0 & 1) continue;
        for (uint32_t i = 0; i < s.count * 4; ++i) p[i] = s.positions[i].load(std::memory_order_relaxed);
        std::atomic_thread_fence(std::memory_order_acquire);
        have = s.seq.load(std::memory_order_relaxed) == q0;
      }
      s.applied_moves = moves;
    }
    if (have && apply_moves("grab_move", s.item, s.indices, p, s.count, 4, false) == SB_OK) {
      applied = true;
      if (const PartMeta* m = scene_.part_meta(s.item)) s.applied_version.store(m->version, std::memory_order_release);
      if (s.own_step && !ended) {
        // Each applied move shows at once: the step stays open, the frame goes out now.
        scene_.publish();
      }
    }
    if (ended) {
      if (s.own_step) {
        if (ended == 2) scene_.cancel_edit();
        else scene_.commit_edit();
      }
      end_slot(s);
    }
  }
  return applied;
}

void SceneEditService::reset() {
  for (Slot& s : slots_) {
    const uint32_t st = s.state.load(std::memory_order_acquire);
    if (st == kFree) continue;
    if (st == kLive) s.ended.store(2, std::memory_order_release);
    else if (st != kClaiming) s.ended.store(1, std::memory_order_release);
  }
  apply_grabs();
  if (scene_.edit_open()) scene_.cancel_edit();
}

}  // namespace sb::app
