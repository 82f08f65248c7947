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

#include <shadowbench/mode.h>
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

// Draws values as a line plot with a progress bar under it, in the window's top-right
// corner (camera pixels turned into shadow points just past the near plane), through
// the overlay. Does nothing without a camera or with fewer than 2 values.
void draw_energy_plot(sb::IOverlay& overlay, const SbCamera& camera, const std::vector<double>& values,
                      double progress);

}  // namespace sb::shadow_edit
