// The scene: object instances, the geometry they built, and the 4D view. The main thread
// owns it; every change publishes a new immutable shadow frame for the haptic thread.
#pragma once

#include <algorithm>
#include <deque>
#include <functional>
#include <optional>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include <shadowbench/mode.h>

#include <core/geometry.h>
#include <core/shadow_frame.h>
#include <core/so4.h>
#include <core/surface_versions.h>
#include <loader/instances.h>

#include "part_diff.h"
#include "workshop_files.h"

namespace sb::app {

// One part's identity (a surface or curve, one SbShadowItem of the frame): a stable id,
// never reused in a session, and versions from one scene-wide counter.
struct PartMeta {
  uint64_t id = 0;
  uint64_t version = 0;   // bumps on every change of the part's geometry
  uint64_t topology = 0;  // bumps when its counts or triangles change
};

struct SceneItem {
  std::unique_ptr<loader::ObjectInstance> object;  // null for an item added by a mode (a sketch)
  std::vector<std::shared_ptr<const core::Surface>> surfaces;
  std::vector<std::shared_ptr<const core::Curve>> curves;
  std::vector<PartMeta> surface_meta, curve_meta;  // parallel to surfaces / curves
  bool visible = true;
  bool edited = false;  // its geometry changed after the build: scenes save the geometry
  // The object plugin a saved item was built by, when that plugin was missing as the scene
  // loaded (object is then null, the geometry the saved one): kept with its parameters so
  // that saving the scene writes them back; a rebuild from parameters is unavailable.
  std::string missing_object;
  std::vector<std::pair<std::string, std::string>> missing_params;
  uint64_t geometry_version = 0;  // bumps on each change of any part, so the renderer re-uploads
  MaterialSpec material;  // its physics ("" name: the object's default, physics_runner.h)
  // The object's id, or "sketch" for an item a mode added.
  std::string object_id() const {
    return object ? object->id() : !missing_object.empty() ? missing_object : std::string("sketch");
  }
};

// Where a part lives: items()[item].surfaces[part] (surface) or .curves[part].
struct PartRef {
  size_t item = 0;
  bool surface = false;
  size_t part = 0;
};

class SceneModel {
 public:
  explicit SceneModel(core::ShadowFrameExchange& frames) : frames_(frames) {}

  // [main] Creates, configures and builds one item, then publishes. False with *error
  // naming the object and the reason; the scene is left as it was.
  bool add_item(loader::PluginHost& host, const SceneItemSpec& spec, std::string* error);
  // [main] Adds the items of specs in order and publishes one frame for them all: a frame
  // analyses every item (sheet crossings are pairwise), so one publish per item made
  // loading N items cost O(N^2) analyses. An item that fails is left out, reported through
  // on_error(index in specs, message). Between items, stop() (when given) may end the
  // load early: the result is then false and nothing is published (the app is quitting).
  bool add_items(loader::PluginHost& host, const std::vector<SceneItemSpec>& specs,
                 const std::function<void(size_t, const std::string&)>& on_error,
                 const std::function<bool()>& stop = {});
  // [main] Removes every item (a station or a restored scene replaces them) and publishes.
  void remove_all_items();
  // [main] Rebuilds item i after a parameter change. On failure the old geometry stays.
  // The parts keep their ids; the undo history is cleared (a rebuild is not undoable).
  bool rebuild(size_t i, std::string* error);

  // ---- Editing (the scene-editing service and undo) ----
  // Every change below checks nothing (SceneEditService does) and publishes one frame,
  // unless a transaction is open (then commit_edit publishes).
  // [main] Where part id lives, or false.
  bool find_part(uint64_t id, PartRef* out) const;
  const PartMeta* part_meta(uint64_t id) const;
  // [main] A new part in a new item without an object (a mode's sketch); its id.
  uint64_t add_part(std::shared_ptr<const core::Surface> s, std::shared_ptr<const core::Curve> c);
  // [main] Replaces part id's geometry; same_topology keeps its topology version (and
  // refits the index instead of building one).
  // moved (may be null): the vertices that moved, when only some did (a drag): a surface's
  // index is then refitted along their leaves' paths only.
  // A surface of the same topology that differs from the part in its positions alone (its
  // tangents absent, or those the moved positions give) takes the positions-only path of
  // move_surface_vertices: the vertices whose bits changed (or moved) go into a recycled
  // version, so s itself is not kept.
  bool replace_part(uint64_t id, std::shared_ptr<const core::Surface> s, std::shared_ptr<const core::Curve> c,
                    bool same_topology, const std::vector<uint32_t>* moved = nullptr);
  bool remove_part(uint64_t id);
  // [main] The positions-only path of a surface part (a drag, a physics step): vertices
  // indices[i] of part id at p[i] (count of each), or every vertex when indices is null
  // (p then holds #V). The new version costs what moved, not the surface: it is made in a
  // recycled buffer (core::SurfaceVersions) from the vertices moved since that buffer's
  // version, its tangents re-estimated next to the moved vertices and its index refitted
  // along their leaves only; frames in flight keep the versions they show. False, nothing
  // changed, for a curve, an unknown id or an index past the end (the caller checks).
  bool move_surface_vertices(uint64_t id, const uint32_t* indices, const glm::dvec4* p, size_t count);
  // [main, tests and the bench] What part id's versions cost so far (zero before a move).
  core::SurfaceVersions::Counts surface_version_counts(uint64_t id) const;
  // [main] The vertices of surface part id whose position or tangents differ between its
  // versions from and to (the renderer's copy and now), sorted, each once; false when
  // its version history cannot tell (core::SurfaceVersions::changed_between): send all.
  bool surface_changed_between(uint64_t id, uint64_t from, uint64_t to, std::vector<uint32_t>* out) const;
  // [main] New positions for several parts (same topology each) as one change and one
  // publish, outside the undo history: a simulation's steps are not edits to undo. Parts
  // that are gone are skipped; false when none was found.
  // A surface's positions (every vertex, #V of them: a physics step) may come bare: the
  // vertices whose bits changed make the part's next version in a recycled buffer (no
  // Surface to build, none allocated once the buffers exist), refitted along their leaves
  // when they are few (< #V / 8), by the flat full refit otherwise. A part whose positions
  // are all unchanged is left as it is (no new version).
  struct PartPositions {
    uint64_t id = 0;
    std::shared_ptr<const core::Surface> surface;  // or
    std::shared_ptr<const core::Curve> curve;      // or
    const glm::dvec4* positions = nullptr;         // a surface's #V positions, read during the call
    size_t count = 0;
  };
  bool move_parts(const std::vector<PartPositions>& parts);
  // [main] Transactions: one undo step each. begin when one is open, commit or cancel
  // when none is: false.
  bool begin_edit(const std::string& label);
  bool commit_edit();
  bool cancel_edit();
  bool edit_open() const { return open_.has_value(); }
  // [main] Undo / redo one step (bit for bit); false when there is none.
  // A step keeps, of a part whose topology it kept, only the vertex ranges that changed
  // with their values before and after (part_diff.h); whole geometry only for a part it
  // added, removed or gave a new topology. A part the step did not change is not kept at
  // all: undo takes it as the scene has it. Undoing a step rebuilds its changed parts
  // from the scene's current ones (a surface's few vertices as a recycled version, like a
  // drag: the renderer sends only them); a simulation that moved them since (move_parts,
  // outside the history) keeps its positions where the step changed nothing.
  bool undo();
  bool redo();
  size_t undo_count() const { return undo_.size(); }
  size_t redo_count() const { return redo_.size(); }
  std::string undo_label() const { return undo_.empty() ? std::string() : undo_.back().label; }
  std::string redo_label() const { return redo_.empty() ? std::string() : redo_.back().label; }
  void clear_history() { undo_.clear(), redo_.clear(), history_bytes_ = 0; }
  // [main] What the undo and redo steps hold [bytes]: their diffs, their whole geometry
  // (counted in full even where the scene shares it) and labels.
  size_t history_bytes() const { return history_bytes_; }
  // [main] The history is bounded by bytes: past the cap the oldest undo steps are dropped
  // (said once in the log), though the newest step is always kept.
  static constexpr size_t kDefaultHistoryCap = size_t(512) << 20;
  // A curve step keeps the curves whole up to this size (before and after together), a
  // diff of their points beyond it.
  static constexpr size_t kWholeCurveBytes = size_t(1) << 20;
  void set_history_cap(size_t bytes) { history_cap_ = bytes; }
  size_t history_cap() const { return history_cap_; }
  // [main] Where the history's one sentence about its cap goes.
  void set_log(std::function<void(const std::string&)> log) { log_ = std::move(log); }
  // [main] Sentences about the last add_items that are not failures (an item loaded from its
  // saved geometry because its object plugin is missing), oldest first; clears them.
  std::vector<std::string> take_notes() {
    std::vector<std::string> n;
    n.swap(notes_);
    return n;
  }
  // [main] The labels of the undo steps, oldest first, and of the redo steps (the next to
  // redo last).
  std::vector<std::string> undo_labels() const {
    std::vector<std::string> l;
    for (const Step& s : undo_) l.push_back(s.label);
    return l;
  }
  std::vector<std::string> redo_labels() const {
    std::vector<std::string> l;
    for (const Step& s : redo_) l.push_back(s.label);
    return l;
  }
  // [main] The next id (ids are never reused in a session); a loaded scene's ids raise it.
  uint64_t new_id() { return next_id_++; }
  void reserve_ids_above(uint64_t id) { next_id_ = std::max(next_id_, id + 1); }
  // [main] wanted when no part has it (and ids above it are reserved), else fallback or a
  // new id.
  uint64_t claim_id(uint64_t wanted, uint64_t fallback = 0);
  uint64_t new_version() { return ++version_counter_; }
  // [main] The two generations of SbShadowView (ABI 1.1).
  uint64_t geometry_generation() const { return geometry_generation_; }
  uint64_t view_generation() const { return view_generation_; }
  // [main] A parameter of an item's object was set (Commands::param_changed, the one way
  // values change): with geometry_generation it keys what depends on the items' parameters
  // (the MQTT leader's scene message), since a value that needs no rebuild moves no geometry.
  void note_params_changed() { ++params_generation_; }
  uint64_t params_generation() const { return params_generation_; }

  std::vector<SceneItem>& items() { return items_; }
  const std::vector<SceneItem>& items() const { return items_; }

  // [main] The view; set_view re-orthonormalises and publishes.
  const core::View4& view() const { return view_; }
  void set_view(const core::View4& view);
  void set_rotation(const glm::dmat4& rotation);

  // [main] Publishes the current items and view as a new shadow frame.
  void publish();
  // [main] Frames published so far (each one analyses the whole scene once).
  uint64_t publish_count() const { return generation_; }
  // [main] The frames this scene publishes into.
  const core::ShadowFrameExchange& frames() const { return frames_; }

  // [main] The range of w over every vertex in the current view, for colour and sound.
  void depth_range(double* w_min, double* w_max) const;
  // [main] The surface vertex nearest to shadow point p (its 4D position and surface), or
  // false when the scene has no surface.
  bool nearest_surface_vertex(const glm::dvec3& p, glm::dvec4* position, const core::Surface** surface) const;
  // [main] Radius of the scene's shadow around the origin (for calibration and camera).
  double shadow_radius() const;

  size_t vertex_count() const;
  size_t triangle_count() const;

 private:
  core::ShadowFrameExchange& frames_;
  std::vector<SceneItem> items_;
  core::View4 view_;
  bool build_item(loader::PluginHost& host, const SceneItemSpec& spec, std::string* error);  // no publish
  void adopt(SceneItem& item, core::Geometry&& g);
  // The geometry of every item, enough to put the scene back bit for bit (shared parts).
  // In a stored step a null part stands for the scene's own part of that id at restore,
  // rebuilt from the step's diff when it has one.
  struct ItemState {
    std::vector<std::shared_ptr<const core::Surface>> surfaces;
    std::vector<std::shared_ptr<const core::Curve>> curves;
    std::vector<PartMeta> surface_meta, curve_meta;
    bool edited = false;
  };
  struct Step {
    std::string label;
    std::vector<ItemState> before, after;
    std::vector<PartDiff> diffs;  // the parts whose topology the step kept
    size_t bytes = 0;
  };
  std::vector<ItemState> capture() const;
  void restore(const std::vector<ItemState>& state, const std::vector<PartDiff>& diffs, bool before);
  // A committed step's parts as diffs (same topology) or whole (otherwise); its bytes.
  void compact(Step& step);
  void push_undo(Step&& step);
  // What a transaction's drags changed, per surface part, as SurfaceVersions recorded it:
  // the diff at commit then compares those vertices only. Valid while each move started
  // from the version the one before made (nothing else changed the part in between).
  struct Tracked {
    std::shared_ptr<const core::Surface> first_input, last_output;
    std::vector<uint32_t> changed;
    bool broken = false;
  };
  std::unordered_map<uint64_t, Tracked> tracked_;
  void changed();  // after a change: publish now, or at commit
  // The positions-only path of surface part r (id): its next version from the recycled
  // buffers (core::SurfaceVersions), moved[i] at p[i] (count of each), every vertex when
  // moved is null; null when SurfaceVersions refuses (an index past the end, a wrong count).
  std::shared_ptr<const core::Surface> next_version(uint64_t id, const PartRef& r, const uint32_t* moved,
                                                    const glm::dvec4* p, size_t count);
  // The same from #V positions p: the vertices whose bits differ from the part's, as a
  // list when they are few, else every vertex. Null with *unchanged when none differs.
  std::shared_ptr<const core::Surface> positions_version(uint64_t id, const PartRef& r, const glm::dvec4* p,
                                                         size_t count, bool* unchanged);
  // A surface version becomes part r's: a new part version, one change.
  void install_version(uint64_t id, const PartRef& r, std::shared_ptr<const core::Surface> s);
  std::vector<uint32_t> publish_moved_;  // positions_version's scratch (kept: no allocation once grown)
  std::vector<glm::dvec4> publish_at_;
  bool hold_publish_ = false;  // move_parts publishes once for all its parts
  uint64_t generation_ = 0;
  uint64_t geometry_generation_ = 0, view_generation_ = 0, params_generation_ = 0;
  bool geometry_dirty_ = true;
  uint64_t next_id_ = 1, version_counter_ = 0;
  std::optional<Step> open_;  // the open transaction
  bool auto_step_ = false;    // open_ was opened by a change outside a transaction
  std::deque<Step> undo_, redo_;
  size_t history_bytes_ = 0, history_cap_ = kDefaultHistoryCap;
  bool cap_said_ = false;
  std::function<void(const std::string&)> log_;
  // Per surface part id that has been moved: its recycled versions.
  std::unordered_map<uint64_t, std::unique_ptr<core::SurfaceVersions>> versions_;
  std::vector<std::string> notes_;
};

// The IScene service modes use: the view and posting events, applied by the app. Every
// method is [main]: from the haptic thread each is refused (SB_ERR_STATE or nothing) and
// logged once (core::refuse_on_haptic), so a tick can never publish a frame or race the
// main thread's event list.
class SceneService final : public sb::IScene {
 public:
  // log receives one sentence per refused set_view (the first of each reason in a row).
  explicit SceneService(SceneModel& scene, std::function<void(const std::string&)> log = {})
      : scene_(scene), log_(std::move(log)) {}
  void set_log(std::function<void(const std::string&)> log) { log_ = std::move(log); }
  void get_view(double* rotation16) noexcept override;
  // Refuses (SB_ERR_INVALID_ARGUMENT, the reason logged, the view unchanged) a matrix that
  // is not a rotation: see core::checked_rotation. Drift within its tolerance is removed.
  int32_t set_view(const double* rotation16) noexcept override;
  void post_event(const SbEvent* event) noexcept override;
  // [main] Events posted since the last call.
  std::vector<SbEvent> take_events();
  // The same, each with the id of the item it is about, as the servo loop gives a tick's:
  // a CONTACT, RELEASE or COLLISION names its item by index (SbEvent::a) in the view the
  // mode's frame() is reading (the frame the loop pins for the call, else the latest); 0
  // for any other event or an index past the view's items.
  std::vector<std::pair<SbEvent, uint64_t>> take_item_events();
  // [main] set_view calls refused for their matrix.
  uint64_t refused_views() const { return refused_views_; }

 private:
  int32_t refuse_view(const std::string& why);
  SceneModel& scene_;
  std::function<void(const std::string&)> log_;
  std::string last_refusal_;  // logged once until another reason (or an accepted view) comes
  uint64_t refused_views_ = 0;
  std::vector<std::pair<SbEvent, uint64_t>> events_;
};

// Row-major 16 doubles <-> glm (column-major).
glm::dmat4 from_row_major(const double* m);
void to_row_major(const glm::dmat4& r, double* m);

}  // namespace sb::app
