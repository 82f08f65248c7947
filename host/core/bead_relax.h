// The bead model of a closed (or open) polygon in R^dim, 2 <= dim <= 16, as KnotPlot relaxes
// knots: beads repel their non-neighbours, neighbours attract (a spring to the rest
// length), the chain resists bending, and each step moves every bead along its force,
// clamped to d_max, except the beads the no-passage rule holds back ("stuck").
//
// Energy, scale-free (L the rest length, so a knot relaxes alike at any size):
//   E_spring = K_a sum_segments ((|e| - L) / L)^2
//   E_bend   = K_b sum_beads (1 - cos(theta)), theta the turning angle at the bead
//   E_rep    = K_r sum_{|i-j| > 1 along the chain} (L/d - L/c)^2 for d = |p_i - p_j| < c
// (the repulsion vanishes smoothly at the cutoff c, so a grid finds its pairs in O(n)).
//
// No passage, exact in any dimension: while every point of segment a moves at most M_a
// and of segment b at most M_b (linear motion of the beads), their distance changes at
// most M = M_a + M_b, so it stays positive throughout when d_before + d_after > M. A move
// is allowed when that holds for every pair of non-adjacent segments and none ends closer
// than the bead radius unless it was already and moves no closer. Two strands never pass
// through each other, so relaxation keeps the knot type of a polygon in R^3 (and keeps a
// curve in R^4 from touching itself).
//
// Plain C++17 and the standard library only: mode plugins link it (sb_bead_relax) as the
// host does. Not thread-safe per instance; instances are independent.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sb::core {

// A chain of beads: points.size() == dim * n.
struct BeadChain {
  uint32_t dim = 3;
  bool closed = true;
  std::vector<double> points;
  uint32_t size() const { return dim ? uint32_t(points.size() / dim) : 0; }
};

struct BeadParams {
  double repulsion = 1.0;    // K_r
  double attraction = 1.0;   // K_a
  double bending = 0.5;      // K_b
  double rest_length = 0;    // L [su]; <= 0: the chain's mean segment length
  double cutoff = 0;         // c [su]; <= 0: 3 L
  double d_max = 0;          // largest move of a bead per step [su]; <= 0: L / 10
  double bead_radius = 0;    // non-adjacent segments keep this apart [su]; <= 0: L / 2
};

struct BeadEnergy {
  double spring = 0, bending = 0, repulsion = 0;
  double total() const { return spring + bending + repulsion; }
};

// The energy of chain under params (params' zeros resolved against this chain).
BeadEnergy bead_energy(const BeadChain& chain, const BeadParams& params);

// The smallest distance between two non-adjacent segments of chain (INFINITY when there
// are none), by brute force: for tests and for choosing a bead radius.
double min_nonadjacent_distance(const BeadChain& chain);

// A uniform grid of items by a centre point each, over the first three coordinates
// (projection to x, y, z shortens no distance, so it bounds neighbours in any dim), its
// occupied cells in a hash table keyed by the exact cell: the broad phase of the
// no-passage checks and the repulsion, for beads, segments and triangles alike.
// Allocates nothing on a rebuild that holds no more items than before.
class HashGrid {
 public:
  // centres: n points of dim doubles; cell > 0 [su]. Centres too far out for the cell
  // (over 1e9 cells from the origin) or not finite: one cell holds every item, so each
  // query reports them all (correct, only slow).
  void build(const double* centres, uint32_t n, uint32_t dim, double cell);
  // Every item whose centre lies within `cell` of p (and others from the 27 cells around
  // p: callers test the exact distance), each once. Valid until the next build.
  template <typename F>
  void near(const double* p, F&& f) const {
    if (used_.empty()) return;
    const Cell c = cell_of(p);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const uint32_t s = find({c.x + dx, c.y + dy, c.z + dz});
          if (s == kNone) continue;
          for (uint32_t k = slots_[s].start; k < slots_[s].start + slots_[s].count; ++k) f(items_[k]);
        }
  }
  // Each unordered pair of items in the same or adjacent cells once, as f(i, j): a
  // superset of the pairs whose centres are within `cell` of each other.
  template <typename F>
  void pairs(F&& f) const {
    for (uint32_t s : used_) {
      const Slot& a = slots_[s];
      for (uint32_t i = a.start; i < a.start + a.count; ++i)
        for (uint32_t j = i + 1; j < a.start + a.count; ++j) f(items_[i], items_[j]);
      // The 13 neighbours after this cell in (dx, dy, dz) order: each adjacent pair once.
      for (int o = 14; o < 27; ++o) {
        const uint32_t t = find({a.x + o / 9 - 1, a.y + (o / 3) % 3 - 1, a.z + o % 3 - 1});
        if (t == kNone) continue;
        const Slot& b = slots_[t];
        for (uint32_t i = a.start; i < a.start + a.count; ++i)
          for (uint32_t j = b.start; j < b.start + b.count; ++j) f(items_[i], items_[j]);
      }
    }
  }
  double cell() const { return cell_; }

 private:
  static constexpr uint32_t kNone = UINT32_MAX;
  struct Cell { int64_t x, y, z; };
  struct Slot { int64_t x = 0, y = 0, z = 0; uint32_t start = 0, count = 0; };  // count 0: empty
  Cell cell_of(const double* p) const;
  uint32_t find(const Cell& c) const;
  uint32_t dim_ = 3, mask_ = 0;
  double cell_ = 1, inv_ = 1;
  bool one_cell_ = false;
  std::vector<Slot> slots_;  // open addressing, mask_ + 1 of them
  std::vector<uint32_t> used_, item_slot_, items_;
};

// The no-passage rule for a move of some beads. Reuses its scratch arrays: after the
// first calls a check allocates nothing unless the chain grows.
class NoPassage {
 public:
  struct Report {
    bool allowed = true;       // (after freezing, when asked) the move passes nothing
    uint32_t frozen = 0;       // beads reset to their start to make it so
    uint32_t segment_a = 0, segment_b = 0;  // the first offending pair (when !allowed or frozen)
    double distance_after = 0;              // its distance after the move [su]
    uint32_t pairs_checked = 0;             // exact segment-segment tests made
  };
  // before and after: the chain's points before and after the move (dim * n each, same
  // chain layout); moved: the beads whose positions differ (others must be equal).
  // freeze false: refuses the whole move at the first offending pair. freeze true: resets
  // the beads of offending pairs in *after to before until the rest is allowed (always
  // ends allowed: nothing moved passes nothing). Costs O(n): it grids the whole chain.
  Report check(uint32_t dim, bool closed, uint32_t n, const double* before, double* after,
               const std::vector<uint32_t>& moved, double bead_radius, bool freeze);

 private:
  friend class EditableChain;
  struct Pair { uint32_t a, b; double d0; };
  // Stamps the segments touching the moved beads; returns the largest segment move.
  double mark_moved(uint32_t dim, bool closed, uint32_t n, const double* before, const double* after,
                    const uint32_t* moved, uint32_t count);
  bool marked(uint32_t s) const { return seg_mark_[s] == stamp_; }
  // Pair (a, b) becomes a candidate when its distance before is under radius + M_a + M_b.
  void consider(uint32_t a, uint32_t b, uint32_t dim, bool closed, uint32_t n, const double* before,
                double bead_radius, Report* r);
  // The candidates after the move; freeze as in check.
  void settle(uint32_t dim, uint32_t n, const double* before, double* after, double bead_radius, bool freeze,
              Report* r);
  std::vector<uint32_t> seg_mark_, moved_segs_;
  uint32_t stamp_ = 0;
  std::vector<double> seg_move_, mids_, half_;  // per segment: largest move, midpoint, half length
  std::vector<Pair> pairs_;
  HashGrid grid_;
};

// A chain edited by repeated moves of a few beads (an editor's drags) under the same
// rule: the broad phase (segment midpoints in a HashGrid) is kept between moves, and
// only the moved window's midpoints are updated; the grid is rebuilt when a move needs a
// larger reach than its cells leave after the midpoints' drift since it was built. So a
// move costs its window, not the chain, and allocates nothing once warm. Owns the points.
class EditableChain {
 public:
  // points: dim * n, 2 <= dim <= 16. A chain with non-finite coordinates refuses every
  // checked move.
  void reset(uint32_t dim, bool closed, std::vector<double> points, double bead_radius);
  const std::vector<double>& points() const { return points_; }
  uint32_t size() const { return dim_ ? uint32_t(points_.size() / dim_) : 0; }
  // Moves bead beads[k] to positions + k * dim (k < count) when check is false or the
  // move passes nothing and keeps the bead radius (NoPassage::check, freeze false);
  // otherwise nothing moves. An index out of range or a non-finite position: refused.
  NoPassage::Report move(const uint32_t* beads, uint32_t count, const double* positions, bool check);
  uint32_t grid_builds() const { return grid_builds_; }  // broad-phase rebuilds so far

 private:
  void rebuild_grid(double reach);
  uint32_t dim_ = 3;
  bool closed_ = true, usable_ = false, grid_valid_ = false;
  double bead_radius_ = 0;
  std::vector<double> points_, after_;  // after_ equals points_ between moves
  std::vector<double> built_mids_;      // segment midpoints when the grid was built
  double grid_cell_ = 0, drift_ = 0, max_half_ = 0;
  uint32_t grid_builds_ = 0, moves_since_build_ = 0;
  NoPassage np_;
};

// A relaxation in progress.
class BeadRelaxer {
 public:
  struct Step {
    bool accepted = false;  // false: the step would have raised the energy (step size halved)
    uint32_t stuck = 0;     // beads the no-passage rule held back
    double energy = 0;      // the energy after this step
    double max_move = 0;    // the largest bead move [su]
  };
  // Refuses (error() non-empty, step() then does nothing) a dim outside [2, 16], fewer than
  // 4 beads (closed) or 3 (open), a size not a multiple of dim, non-finite coordinates,
  // coincident neighbours or negative or non-finite parameters.
  explicit BeadRelaxer(BeadChain chain, const BeadParams& params = {});
  const std::string& error() const { return error_; }
  // One damped step: each bead moves h * force (clamped to d_max), the no-passage rule
  // holds back what would pass; a step that would raise the energy is undone and h halved.
  Step step();
  const BeadChain& chain() const { return chain_; }
  const BeadParams& params() const { return params_; }  // zeros resolved
  BeadEnergy energy() const { return energy_; }

 private:
  BeadEnergy evaluate(const std::vector<double>& pts, std::vector<double>* grad);
  BeadChain chain_;
  BeadParams params_;
  std::string error_;
  BeadEnergy energy_;
  std::vector<double> grad_, trial_, trial_grad_;
  std::vector<uint32_t> all_beads_;
  HashGrid rep_grid_;  // beads by cutoff cells, for the repulsion
  NoPassage no_passage_;
  double h_ = 0;
};

}  // namespace sb::core
