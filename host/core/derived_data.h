// Facts derived from scene geometry, each with one owner: computed on first request, kept
// for what it depends on (the geometry's identity, and the view where it matters) and
// shared by every consumer: the shadow frame, its background worker, the crossing marks,
// --info and the UI's item summaries.
//
// Keys hold the geometry weakly (an entry whose geometry has gone is dropped and never
// keeps it alive) and each kind keeps only its few most recent keys: a drag makes a new
// view per frame, and what comes back is the current view asked for by another consumer.
// A second request for a key being computed waits for that computation instead of
// repeating it.
//
// Threads: [main] and background threads, never [haptic] (requests lock and allocate; the
// haptic thread reads what a shadow frame took from here).
#pragma once

#include <atomic>
#include <cstddef>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "geometry.h"
#include "knots/colourings.h"
#include "knots/knot_diagram.h"
#include "knots/naming.h"
#include "shadow_frame.h"
#include "so4.h"
#include "surface_diagram.h"
#include "surface_intersections.h"

namespace sb::core {

using CurveSet = std::vector<std::shared_ptr<const Curve>>;
using SurfaceSet = std::vector<std::shared_ptr<const Surface>>;
// Per surface of a SurfaceSet (make_sheet_crossings).
using SheetCrossingsSet = std::vector<std::shared_ptr<const SheetCrossings>>;

// knots::analyse of some curves under one view.
struct KnotAnalysis {
  std::optional<knots::KnotDiagram> diagram;
  std::string error;  // why there is no diagram (analyse's error, or an exception's text)
};

// The invariants of an analysed diagram.
struct KnotInvariants {
  knots::Polynomial jones;
  std::optional<knots::Polynomial> alexander;  // knots only (one component)
};

class DerivedData {
 public:
  DerivedData();
  ~DerivedData();
  DerivedData(const DerivedData&) = delete;
  DerivedData& operator=(const DerivedData&) = delete;

  // The crossings, Gauss and PD codes of curves (together, as one link) under view.
  std::shared_ptr<const KnotAnalysis> knot_analysis(const CurveSet& curves, const View4& view);
  // Jones and Alexander of knot_analysis(curves, view); null when that has no diagram.
  std::shared_ptr<const KnotInvariants> knot_invariants(const CurveSet& curves, const View4& view);
  // knots::knot_colourings of knot_analysis(curves, view): the arcs of the view's diagram
  // and its Fox 3-, 5-, 7-colourings. Null when that has no diagram.
  std::shared_ptr<const knots::KnotColourings> knot_colourings(const CurveSet& curves, const View4& view);
  // knots::identify_diagram of that diagram and its invariants against the census table at
  // census_path (one table per process): the name, HOMFLY-PT, simplification, volume.
  // Null when there is no diagram.
  std::shared_ptr<const knots::KnotIdentity> knot_identity(const CurveSet& curves, const View4& view,
                                                           const std::string& census_path);

  // shadow_self_intersections(*s, view) (the result does not depend on threads). With
  // cancel raised during the computation the result is incomplete and not kept.
  std::shared_ptr<const std::vector<ShadowCurve>> shadow_curves(const std::shared_ptr<const Surface>& s,
                                                                const View4& view, unsigned threads = 1,
                                                                const std::atomic<bool>* cancel = nullptr);
  // make_sheet_crossings(surfaces, view): for one surface, from shadow_curves. Cancel as above.
  std::shared_ptr<const SheetCrossingsSet> sheet_crossings(const SurfaceSet& surfaces, const View4& view,
                                                           unsigned threads = 1,
                                                           const std::atomic<bool>* cancel = nullptr);
  // The same if already computed, else null; never computes nor waits.
  std::shared_ptr<const SheetCrossingsSet> find_sheet_crossings(const SurfaceSet& surfaces, const View4& view);

  // shadow_double_curves(*s, view): the curves of shadow_curves with what says whether the
  // view is generic (shadow_curves is this one's curves). Cancel as above.
  std::shared_ptr<const ShadowDoubleCurves> double_curves(const std::shared_ptr<const Surface>& s, const View4& view,
                                                          unsigned threads = 1,
                                                          const std::atomic<bool>* cancel = nullptr);
  // The broken surface diagram of *s under view and its invariants, from double_curves.
  // The sheet crossings worker computes it after each view change. Cancel as above.
  std::shared_ptr<const SurfaceDiagram> surface_diagram(const std::shared_ptr<const Surface>& s, const View4& view,
                                                        unsigned threads = 1,
                                                        const std::atomic<bool>* cancel = nullptr);
  // The same if already computed, else null; never computes nor waits.
  std::shared_ptr<const SurfaceDiagram> find_surface_diagram(const std::shared_ptr<const Surface>& s,
                                                             const View4& view);

  // check_embedded_r4 of the parts (one item's surfaces): it does not depend on the view.
  std::shared_ptr<const EmbeddingCheck> embedding(const SurfaceSet& parts);

  // [tests] How many times each fact has been computed (not served from the cache).
  struct Counts {
    size_t knot_analyses = 0, knot_invariants = 0, shadow_curves = 0, sheet_crossings = 0, embedding_checks = 0;
    size_t surface_diagrams = 0;
    size_t knot_identities = 0;
    size_t knot_colourings = 0;
  };
  Counts counts() const;

 private:
  struct Tables;
  std::unique_ptr<Tables> t_;
};

// The process's derived data, shared by the frame, the app and the render passes.
DerivedData& derived_data();

// Two views give the same projection (bit-equal rotation, same projection and eye).
bool same_view(const View4& a, const View4& b);

}  // namespace sb::core
