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
  // ends allowed: nothing moved passes nothing).
  Report check(uint32_t dim, bool closed, uint32_t n, const double* before, double* after,
               const std::vector<uint32_t>& moved, double bead_radius, bool freeze);

 private:
  std::vector<uint32_t> seg_cell_, cell_start_, cell_items_, moved_segs_, seg_mark_;
  std::vector<double> seg_move_;
  struct Pair { uint32_t a, b; double d0; };
  std::vector<Pair> pairs_;
};

// A uniform hash grid of items by a centre point each, over the first three coordinates
// (projection to x, y, z shortens no distance, so it bounds neighbours in any dim): the
// broad phase of the no-passage checks, for beads, segments and triangles alike.
class HashGrid {
 public:
  // centres: n points of dim doubles; cell > 0 [su].
  void build(const double* centres, uint32_t n, uint32_t dim, double cell);
  // The items whose centre lies in one of the 27 cells around p, each once (and maybe a
  // few others: callers test the exact distance). Valid until the next build.
  template <typename F>
  void near(const double* p, F&& f) const {
    uint32_t buckets[27];
    const uint32_t m = around(p, buckets);
    for (uint32_t q = 0; q < m; ++q)
      for (uint32_t k = start_[buckets[q]]; k < start_[buckets[q] + 1]; ++k) f(items_[k]);
  }

 private:
  uint32_t around(const double* p, uint32_t* buckets) const;
  uint32_t dim_ = 3, mask_ = 0;
  double cell_ = 1;
  std::vector<uint32_t> keys_, start_, items_;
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
  std::vector<uint32_t> cell_keys_, cell_start_, cell_items_;
  NoPassage no_passage_;
  double h_ = 0;
};

}  // namespace sb::core
