// Relaxation of one curve item through the scene-editing service, shared by the
// shadow_edit and sketch modes: a run is one undo step (a transaction from start to
// finish), a few bead steps per frame so the UI stays live, the energy history for the
// live plot and the progress for the bar. The bead model's no-passage rule
// (core/bead_relax.h) holds back every step that would pass a strand through another,
// so a run never changes the knot type.
//
// [main] only: it calls the service, which is main-only.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <shadowbench/host.h>
#include <shadowbench/mode.h>
#include <shadowbench/plugin.h>
#include <shadowbench/scene_edit.h>

#include "core/bead_relax.h"

namespace sb::shadow_edit {

class RelaxRun {
 public:
  // Starts on curve item id (opens the transaction); false with *why when it cannot be
  // relaxed (not a curve, too few points, a transaction already open).
  bool start(sb::ISceneEdit& ed, uint64_t id, uint32_t total_steps, std::string* why);
  // Runs up to steps bead steps and hands the positions to the scene. Returns false once
  // the run has ended (all steps done, or the step size collapsed: a local minimum); the
  // caller then calls finish.
  bool advance(sb::ISceneEdit& ed, uint32_t steps);
  // Commits the run (one undo step).
  void finish(sb::ISceneEdit& ed);
  bool active() const { return relaxer_ != nullptr; }
  uint64_t item() const { return id_; }
  double progress() const { return total_ ? double(done_) / total_ : 0.0; }  // 0..1
  const std::vector<double>& energies() const { return energies_; }  // one per step, the latest last
  double energy() const { return energies_.empty() ? 0.0 : energies_.back(); }

 private:
  std::unique_ptr<core::BeadRelaxer> relaxer_;
  std::vector<double> out_;
  std::vector<double> energies_;
  uint64_t id_ = 0;
  uint32_t dim_ = 3, total_ = 0, done_ = 0, refused_in_a_row_ = 0;
};

// The services an editing mode uses, asked for at activate: the scene-editing service
// (null, with a warning naming the mode, where the host has none) and the overlay (null
// where there is none: nothing is drawn).
struct EditServices {
  sb::ISceneEdit* edit = nullptr;
  sb::IOverlay* overlay = nullptr;
};
EditServices query_edit_services(sb::IHost* host, const char* mode_id);

// The relax controls of a mode, one block of its parameter table: `relax` (the button,
// also toggled by the R key), `relax_steps`, `relax_per_frame`, and the read-only `energy`
// and `relax_progress` (%), in that order from index `first`. The mode says which curve
// and when; this owns the run and keeps the parameters in step with it.
class RelaxControl {
 public:
  static constexpr uint32_t PARAM_COUNT = 5;
  // The block's declarations, for the mode's table; relax_label names what is relaxed.
  static std::vector<sb::ParamDecl> params(const char* relax_label);
  RelaxControl(sb::ParamTable& params, uint32_t first) : params_(params), first_(first) {}

  // [main] The R key: switches the relax button.
  void toggle();
  // [main] Once a frame. While the button is on and allowed (nothing else edits), starts a
  // run on the item pick() names (SB_NO_ITEM with *why: the button goes off and host logs
  // "cannot relax: why") and advances it by relax_per_frame steps; ends the run when it is
  // done, the button goes off or allowed goes false.
  template <class Pick>
  void frame(sb::ISceneEdit& ed, sb::IHost* host, bool allowed, Pick&& pick) {
    const bool wanted = on() && allowed;
    if (wanted && !run_.active()) {
      std::string why;
      const uint64_t id = pick(&why);
      if (id == SB_NO_ITEM || !run_.start(ed, id, steps(), &why)) return refuse(host, why);
    }
    if (!run_.active()) return;
    if (!wanted || !run_.advance(ed, per_frame())) stop(ed);
    show();
  }
  // [main] Ends a run (one undo step) and switches the button off.
  void stop(sb::ISceneEdit& ed);
  // [main] Commits a run still open (a mode's deactivate).
  void finish(sb::ISceneEdit& ed) { run_.finish(ed); }
  bool active() const { return run_.active(); }
  const RelaxRun& run() const { return run_; }
  // [main] The energy plot of the latest run while it has two values or more.
  void draw(sb::IOverlay* overlay, const SbCamera* camera) const;

 private:
  bool on() const;
  uint32_t steps() const;
  uint32_t per_frame() const;
  void refuse(sb::IHost* host, const std::string& why);
  void show();  // energy and progress into the read-only parameters
  sb::ParamTable& params_;
  uint32_t first_;
  RelaxRun run_;
};

// Draws values as a line plot with a progress bar under it, in the window's top-right
// corner (camera pixels turned into shadow points just past the near plane), through
// the overlay. Does nothing without a camera or with fewer than 2 values.
void draw_energy_plot(sb::IOverlay& overlay, const SbCamera& camera, const std::vector<double>& values,
                      double progress);

}  // namespace sb::shadow_edit
