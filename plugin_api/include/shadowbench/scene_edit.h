// Host service: editing the scene's geometry, for modes (sketching, shadow editing).
//
// Added in ABI 1.1 as a separate service: a mode asks
// IHost::query_service(SB_SERVICE_SCENE_EDIT) and must work without it (null in 1.0 hosts).
// Not included by shadowbench.h; include it where it is used.
//
// Items. Every curve or surface in the scene (one SbShadowItem of the frame) has a stable
// 64-bit id, never 0 and never reused in a session, saved with the scene; SbShadowItem::
// item_id names it in every frame. Each item has its own geometry version (bumped by every
// change to it); the frame's geometry generation bumps when any item changes, its view
// generation when the view does (SbShadowView, shadow.h).
//
// Positions are object space, row-major #V by 4 when the host hands them out (3D items
// have w = 0) and #V by dim (3 or 4) when a plugin hands them in. To turn a shadow point
// back into object space use sb::unproject_point (shadow.h).
//
// Transactions and undo. Changes are grouped between begin_edit and commit_edit (or
// cancel_edit); a commit is one undo step and publishes one frame. A change made outside
// a transaction is a transaction of its own (one undo step, one frame). The user undoes
// and redoes with Ctrl+Z / Ctrl+Shift+Z, the UI's buttons or the `undo` / `redo` script
// steps; undo and redo restore geometry bit for bit. An open transaction is cancelled when
// the mode is deactivated.
//
// Checks. The host checks every value before it changes anything: ids, counts, dim,
// finite coordinates, triangle indices, struct sizes. A refused call returns an error,
// logs one line saying why (prefixed with the plugin's id) and leaves the scene as it was.
// A refusal inside a transaction does not cancel it: the calls before it stand.
//
// Threads. Every method is [main] (refused on the haptic thread with SB_ERR_STATE, logged
// once from main, nothing changed) except the grab channel, which is [haptic or main].
//
// The grab channel lets a tick move a few vertices at the haptic rate: grab_begin claims
// one of SB_GRAB_MAX_SLOTS preallocated slots for up to SB_GRAB_MAX_VERTICES vertices of
// one item; grab_move hands the slot new positions (the newest wins); grab_end lets go.
// None of them allocates, locks or waits. The main thread applies the newest positions of
// every live slot once per frame (and once per control step in a scripted run) as a
// positions-only change (the cheap path: a BVH refit and an upload of that item alone)
// and publishes: the frame the haptic thread reads shows them within one frame. A whole
// grab, from grab_begin to grab_end, is one undo step (or part of the open transaction).
#pragma once

#include "abi.h"
#include "object.h"

#define SB_SERVICE_SCENE_EDIT "sb.scene_edit.v1"  // sb::ISceneEdit

#define SB_NO_ITEM 0ull            // an item id that names nothing
#define SB_GRAB_MAX_SLOTS 4u       // grabs live at once, over every plugin
#define SB_GRAB_MAX_VERTICES 256u  // vertices one grab may move

extern "C" {

enum SbItemKind : uint32_t {
  SB_ITEM_CURVE = 1,
  SB_ITEM_SURFACE = 2,
};

enum SbItemFlags : uint32_t {
  SB_ITEM_FROM_OBJECT = 1u << 0,  // built by an object plugin (its id and parameters are kept)
  SB_ITEM_EDITED = 1u << 1,       // its geometry was changed after the build (saved as geometry)
  SB_ITEM_ADDED = 1u << 2,        // added through this service (a sketch), no object plugin
};

// What the host says about one item. The caller sets struct_size (at least
// SB_ITEM_INFO_SIZE_1_1); the host writes no more than that many bytes.
struct SbItemInfo {
  uint32_t struct_size;
  uint32_t kind;              // SbItemKind
  uint64_t id;                // never SB_NO_ITEM
  uint64_t geometry_version;  // bumps on every change of this item's geometry
  uint64_t topology_version;  // bumps when its topology (counts, triangles, closed) changes
  uint32_t dim;               // 3 or 4, as declared by whoever made it
  uint32_t vertex_count;      // #V (curve points)
  uint32_t triangle_count;    // 0 for a curve
  uint32_t closed_curve;      // curves: 1 if the last point joins the first
  uint32_t flags;             // SbItemFlags
  uint32_t index;             // its index in the current frame's SbShadowView::items
  const char* name;           // part name, UTF-8, never null; valid until the next call of this service
};
#define SB_ITEM_INFO_SIZE_1_1 64u

// The state of a grab slot, from grab_status.
enum SbGrabState : uint32_t {
  SB_GRAB_FREE = 0,      // no such grab (never begun, or ended and applied)
  SB_GRAB_PENDING = 1,   // begun; the main thread has not checked it yet
  SB_GRAB_LIVE = 2,      // checked; moves are being applied
  SB_GRAB_REFUSED = 3,   // the main thread refused it (unknown item, index past #V, non-finite
                         // move); nothing of it was applied; the reason is in the log.
                         // grab_end frees the slot.
};

}  // extern "C"

namespace sb {

class ISceneEdit {
 public:
  // ---- reading ----
  // [main] Number of items in the scene (the current frame's SbShadowView::item_count).
  virtual uint32_t item_count() noexcept = 0;
  // [main] The id of the item at index (the frame's order), or SB_NO_ITEM past the end.
  virtual uint64_t item_id_at(uint32_t index) noexcept = 0;
  // [main] Fills *out for item id. SB_ERR_INVALID_ARGUMENT for an unknown id, SB_ERR_SIZE
  // when out->struct_size < SB_ITEM_INFO_SIZE_1_1.
  virtual int32_t item_info(uint64_t id, SbItemInfo* out) noexcept = 0;
  // [main] Copies the item's current positions (object space, #V by 4, w = 0 for 3D items)
  // into out, at most capacity vertices; *vertex_count = #V (always set). out may be null
  // with capacity 0 to ask the count. These are the positions of the latest change, which
  // the current frame shows once it is published.
  virtual int32_t read_positions(uint64_t id, double* out, uint32_t capacity, uint32_t* vertex_count) noexcept = 0;
  // [main] Copies a surface's triangles (#F by 3) into out, at most capacity triangles;
  // *triangle_count = #F. SB_ERR_INVALID_ARGUMENT for a curve or an unknown id.
  virtual int32_t read_triangles(uint64_t id, uint32_t* out, uint32_t capacity, uint32_t* triangle_count) noexcept = 0;

  // ---- transactions ----
  // [main] Opens a transaction named label (shown in the undo list; copied; may be null).
  // SB_ERR_STATE when one is already open (transactions do not nest).
  virtual int32_t begin_edit(const char* label) noexcept = 0;
  // [main] Closes the open transaction: one undo step (none when nothing changed) and one
  // published frame. SB_ERR_STATE when none is open.
  virtual int32_t commit_edit() noexcept = 0;
  // [main] Undoes every change since begin_edit (bit for bit) and closes the transaction;
  // no undo step. SB_ERR_STATE when none is open.
  virtual int32_t cancel_edit() noexcept = 0;

  // ---- changes ----
  // [main] Adds a curve (SbCurve, object.h: dim 3 or 4, point_count >= 2, finite). The
  // scene owns it and saves it in scene files (inline, as a point list); arrays are
  // copied before return. *out_id = its new id (may be null).
  virtual int32_t add_curve(const SbCurve* curve, uint64_t* out_id) noexcept = 0;
  // [main] Adds a surface (SbSurface, object.h; saved as a 4OFF file beside the scene).
  virtual int32_t add_surface(const SbSurface* surface, uint64_t* out_id) noexcept = 0;
  // [main] Replaces the positions of item id, keeping its topology: vertex_count must be
  // the item's #V and dim 3 or 4 (dim 3 keeps w = 0). positions are #V by dim, copied.
  // The cheap path: the host refits the item's BVH and uploads only its positions.
  virtual int32_t replace_positions(uint64_t id, const double* positions, uint32_t vertex_count,
                                    uint32_t dim) noexcept = 0;
  // [main] Replaces positions of some vertices only: indices[k] gets positions[k*dim ..].
  // Every index must be < #V (else the call is refused as a whole).
  virtual int32_t move_vertices(uint64_t id, const uint32_t* indices, const double* positions, uint32_t count,
                                uint32_t dim) noexcept = 0;
  // [main] Replaces the whole geometry of a curve item (any point count); the id stays.
  virtual int32_t replace_curve(uint64_t id, const SbCurve* curve) noexcept = 0;
  // [main] Replaces the whole geometry of a surface item; the id stays.
  virtual int32_t replace_surface(uint64_t id, const SbSurface* surface) noexcept = 0;
  // [main] Removes item id from the scene (undoable; its id is not reused).
  virtual int32_t remove_item(uint64_t id) noexcept = 0;

  // ---- the grab channel, [haptic or main], lock-free, no allocation ----
  // Claims a slot for count (1..SB_GRAB_MAX_VERTICES) vertices of item id (indices copied);
  // *out_handle = the grab's handle (never 0). SB_ERR_STATE when every slot is in use,
  // SB_ERR_INVALID_ARGUMENT for null pointers or a count out of range. The item and the
  // indices are checked on the main thread (see grab_status).
  virtual int32_t grab_begin(uint64_t id, const uint32_t* indices, uint32_t count, uint32_t* out_handle) noexcept = 0;
  // New positions for the grabbed vertices, in grab_begin's order: count (the grab's count)
  // by 4 doubles, object space. Copied into the slot; the newest set wins. Non-finite
  // values are refused here (SB_ERR_INVALID_ARGUMENT, the slot keeps its last set).
  virtual int32_t grab_move(uint32_t handle, const double* positions4, uint32_t count) noexcept = 0;
  // Ends the grab: the main thread applies the last positions (cancel = 0) or puts the
  // vertices back where they were at grab_begin (cancel = 1), then frees the slot.
  virtual int32_t grab_end(uint32_t handle, uint32_t cancel) noexcept = 0;
  // The slot's SbGrabState, and in *applied_version (may be null) the item's geometry
  // version that first showed the newest applied move (0 before any).
  virtual uint32_t grab_status(uint32_t handle, uint64_t* applied_version) noexcept = 0;

 protected:
  ~ISceneEdit() = default;  // never deleted through this interface
};

}  // namespace sb
