#include "derived_data.h"

#include <cstring>
#include <exception>
#include <list>

namespace sb::core {

bool same_view(const View4& a, const View4& b) {
  return a.projection == b.projection && a.eye_distance == b.eye_distance &&
         std::memcmp(&a.rotation, &b.rotation, sizeof a.rotation) == 0;
}

namespace {

// What a fact depends on: some geometry (by identity, held weakly) and maybe a view.
struct Key {
  std::vector<const void*> ids;
  std::vector<std::weak_ptr<const void>> geometry;
  std::optional<View4> view;
};

template <class G>
Key key_of(const std::vector<std::shared_ptr<const G>>& geometry, const std::optional<View4>& view) {
  Key k;
  for (const auto& g : geometry) {
    k.ids.push_back(g.get());
    k.geometry.emplace_back(g);
  }
  k.view = view;
  return k;
}

bool alive(const Key& k) {
  for (const auto& g : k.geometry)
    if (g.expired()) return false;
  return true;
}

bool same_key(const Key& a, const Key& b) {
  if (a.ids != b.ids || a.view.has_value() != b.view.has_value()) return false;
  return !a.view || same_view(*a.view, *b.view);
}

// The most recent keys of one kind of fact. A key's value is computed by the first
// requester while holding its cell's compute mutex, so a second one waits for it; the
// table's mutex is never held while computing.
template <class R>
class Table {
 public:
  explicit Table(size_t capacity) : capacity_(capacity) {}

  std::shared_ptr<const R> find(const Key& key) {
    std::lock_guard lock(mutex_);
    for (const Entry& e : entries_)
      if (same_key(e.key, key) && alive(e.key)) return e.cell->value;
    return nullptr;
  }

  // compute() returns the value and whether it is complete (an incomplete one is handed
  // out but not kept).
  template <class Compute>
  std::shared_ptr<const R> get(const Key& key, Compute&& compute) {
    std::shared_ptr<Cell> cell;
    {
      std::lock_guard lock(mutex_);
      for (auto it = entries_.begin(); it != entries_.end();) {
        if (!alive(it->key)) {
          it = entries_.erase(it);
        } else if (same_key(it->key, key)) {
          if (it->cell->value) return it->cell->value;
          cell = it->cell;
          entries_.splice(entries_.begin(), entries_, it);  // most recent first
          break;
        } else {
          ++it;
        }
      }
      if (!cell) {
        cell = std::make_shared<Cell>();
        entries_.push_front(Entry{key, cell});
        while (entries_.size() > capacity_) entries_.pop_back();
      }
    }
    std::lock_guard computing(cell->compute);
    {
      std::lock_guard lock(mutex_);
      if (cell->value) return cell->value;
    }
    auto [value, complete] = compute();
    if (complete) {
      std::lock_guard lock(mutex_);
      cell->value = value;
    }
    return value;
  }

 private:
  struct Cell {
    std::mutex compute;
    std::shared_ptr<const R> value;  // under the table's mutex
  };
  struct Entry {
    Key key;
    std::shared_ptr<Cell> cell;
  };
  const size_t capacity_;
  std::mutex mutex_;
  std::list<Entry> entries_;
};

bool raised(const std::atomic<bool>* cancel) { return cancel && cancel->load(std::memory_order_relaxed); }

}  // namespace

struct DerivedData::Tables {
  // A few views each: the current one and those just before (the worker may still be on one).
  Table<KnotAnalysis> knots{8};
  Table<KnotInvariants> invariants{8};
  Table<knots::KnotIdentity> identities{8};
  Table<knots::KnotColourings> colourings{8};
  Table<ShadowDoubleCurves> double_curves{4};
  Table<SheetCrossingsSet> sheets{4};
  Table<EmbeddingCheck> embedding{16};  // one per item geometry
  Table<SurfaceDiagram> diagrams{4};
  std::atomic<size_t> n_knots{0}, n_invariants{0}, n_curves{0}, n_sheets{0}, n_embedding{0};
  std::atomic<size_t> n_diagrams{0};
  std::atomic<size_t> n_identities{0};
  std::atomic<size_t> n_colourings{0};
};

DerivedData::DerivedData() : t_(std::make_unique<Tables>()) {}
DerivedData::~DerivedData() = default;

std::shared_ptr<const KnotAnalysis> DerivedData::knot_analysis(const CurveSet& curves, const View4& view) {
  return t_->knots.get(key_of(curves, view), [&] {
    t_->n_knots.fetch_add(1, std::memory_order_relaxed);
    auto a = std::make_shared<KnotAnalysis>();
    std::vector<const Curve*> ptrs;
    for (const auto& c : curves) ptrs.push_back(c.get());
    try {
      a->diagram = knots::analyse(ptrs, view, &a->error);
    } catch (const std::exception& e) {
      a->diagram.reset();
      a->error = e.what();
    }
    return std::pair{std::shared_ptr<const KnotAnalysis>(std::move(a)), true};
  });
}

std::shared_ptr<const KnotInvariants> DerivedData::knot_invariants(const CurveSet& curves, const View4& view) {
  const std::shared_ptr<const KnotAnalysis> a = knot_analysis(curves, view);
  if (!a->diagram) return nullptr;
  return t_->invariants.get(key_of(curves, view), [&] {
    t_->n_invariants.fetch_add(1, std::memory_order_relaxed);
    auto v = std::make_shared<KnotInvariants>();
    v->jones = knots::jones(*a->diagram);
    if (a->diagram->components == 1) v->alexander = knots::alexander(*a->diagram);
    return std::pair{std::shared_ptr<const KnotInvariants>(std::move(v)), true};
  });
}

std::shared_ptr<const knots::KnotColourings> DerivedData::knot_colourings(const CurveSet& curves, const View4& view) {
  const std::shared_ptr<const KnotAnalysis> a = knot_analysis(curves, view);
  if (!a->diagram) return nullptr;
  return t_->colourings.get(key_of(curves, view), [&] {
    t_->n_colourings.fetch_add(1, std::memory_order_relaxed);
    return std::pair{std::make_shared<const knots::KnotColourings>(knots::knot_colourings(*a->diagram)), true};
  });
}

std::shared_ptr<const knots::KnotIdentity> DerivedData::knot_identity(const CurveSet& curves, const View4& view,
                                                                     const std::string& census_path) {
  const std::shared_ptr<const KnotAnalysis> a = knot_analysis(curves, view);
  const std::shared_ptr<const KnotInvariants> inv = knot_invariants(curves, view);
  if (!a->diagram || !inv) return nullptr;
  return t_->identities.get(key_of(curves, view), [&] {
    t_->n_identities.fetch_add(1, std::memory_order_relaxed);
    return std::pair{std::make_shared<const knots::KnotIdentity>(
                         knots::identify_diagram(*a->diagram, inv->jones, inv->alexander, census_path)),
                     true};
  });
}

std::shared_ptr<const std::vector<ShadowCurve>> DerivedData::shadow_curves(const std::shared_ptr<const Surface>& s,
                                                                           const View4& view, unsigned threads,
                                                                           const std::atomic<bool>* cancel) {
  const auto dc = double_curves(s, view, threads, cancel);
  return std::shared_ptr<const std::vector<ShadowCurve>>(dc, &dc->curves);  // shares dc's ownership
}

std::shared_ptr<const ShadowDoubleCurves> DerivedData::double_curves(const std::shared_ptr<const Surface>& s,
                                                                     const View4& view, unsigned threads,
                                                                     const std::atomic<bool>* cancel) {
  return t_->double_curves.get(key_of(SurfaceSet{s}, view), [&] {
    t_->n_curves.fetch_add(1, std::memory_order_relaxed);
    ShadowOptions options;
    options.threads = threads;
    options.cancel = cancel;
    auto c = std::make_shared<const ShadowDoubleCurves>(shadow_double_curves(*s, view, options));
    return std::pair{c, !raised(cancel)};
  });
}

std::shared_ptr<const SurfaceDiagram> DerivedData::surface_diagram(const std::shared_ptr<const Surface>& s,
                                                                   const View4& view, unsigned threads,
                                                                   const std::atomic<bool>* cancel) {
  return t_->diagrams.get(key_of(SurfaceSet{s}, view), [&] {
    const auto dc = double_curves(s, view, threads, cancel);
    if (raised(cancel)) return std::pair{std::make_shared<const SurfaceDiagram>(), false};
    t_->n_diagrams.fetch_add(1, std::memory_order_relaxed);
    auto d = std::make_shared<const SurfaceDiagram>(core::surface_diagram(*s, view, *dc));
    return std::pair{d, true};
  });
}

std::shared_ptr<const SurfaceDiagram> DerivedData::find_surface_diagram(const std::shared_ptr<const Surface>& s,
                                                                        const View4& view) {
  return t_->diagrams.find(key_of(SurfaceSet{s}, view));
}

std::shared_ptr<const SheetCrossingsSet> DerivedData::sheet_crossings(const SurfaceSet& surfaces, const View4& view,
                                                                      unsigned threads,
                                                                      const std::atomic<bool>* cancel) {
  return t_->sheets.get(key_of(surfaces, view), [&] {
    t_->n_sheets.fetch_add(1, std::memory_order_relaxed);
    std::shared_ptr<SheetCrossingsSet> x;
    if (surfaces.size() == 1) {
      // A surface's own curves, as the marks and --info ask for them.
      const auto curves = shadow_curves(surfaces[0], view, threads, cancel);
      x = std::make_shared<SheetCrossingsSet>(1, sheet_crossings_of_one(*curves));
    } else {
      std::vector<const Surface*> ptrs;
      for (const auto& s : surfaces) ptrs.push_back(s.get());
      x = std::make_shared<SheetCrossingsSet>(make_sheet_crossings(ptrs, view, threads, cancel));
    }
    return std::pair{std::shared_ptr<const SheetCrossingsSet>(std::move(x)), !raised(cancel)};
  });
}

std::shared_ptr<const SheetCrossingsSet> DerivedData::find_sheet_crossings(const SurfaceSet& surfaces,
                                                                           const View4& view) {
  return t_->sheets.find(key_of(surfaces, view));
}

std::shared_ptr<const EmbeddingCheck> DerivedData::embedding(const SurfaceSet& parts) {
  return t_->embedding.get(key_of(parts, std::nullopt), [&] {
    t_->n_embedding.fetch_add(1, std::memory_order_relaxed);
    std::shared_ptr<const EmbeddingCheck> e;
    if (parts.size() == 1) {
      e = std::make_shared<const EmbeddingCheck>(check_embedded_r4(*parts[0]));
    } else {
      std::vector<Surface> copies;  // once per geometry
      for (const auto& s : parts) copies.push_back(*s);
      e = std::make_shared<const EmbeddingCheck>(check_embedded_r4(copies));
    }
    return std::pair{e, true};
  });
}

DerivedData::Counts DerivedData::counts() const {
  Counts c;
  c.knot_analyses = t_->n_knots.load(std::memory_order_relaxed);
  c.knot_invariants = t_->n_invariants.load(std::memory_order_relaxed);
  c.shadow_curves = t_->n_curves.load(std::memory_order_relaxed);
  c.sheet_crossings = t_->n_sheets.load(std::memory_order_relaxed);
  c.embedding_checks = t_->n_embedding.load(std::memory_order_relaxed);
  c.surface_diagrams = t_->n_diagrams.load(std::memory_order_relaxed);
  c.knot_identities = t_->n_identities.load(std::memory_order_relaxed);
  c.knot_colourings = t_->n_colourings.load(std::memory_order_relaxed);
  return c;
}

DerivedData& derived_data() {
  static DerivedData d;
  return d;
}

}  // namespace sb::core
