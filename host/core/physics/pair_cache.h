// Candidate element pairs kept between steps, with certified distance budgets (the World's
// broad phase and the fast path of its safety pass; docs/PHYSICS.md explains why it is sound).
//
// Two facts carry everything. (1) A pair's distance changes no faster than the motion of
// its vertices relative to each other. Split every body into frames (a rigid or fixed body
// is one frame; a self-colliding cloth is cut into patches of about 64 vertices, so that a
// region moving as one costs nothing even while the cloth as a whole deforms): each step a
// frame's motion is the rigid map that best fits its vertices' (mean translation and a
// fitted rotation), each element accumulates S += (its vertices' largest residual off its
// frame's map, plus the rotation's blend inside the step), each pair of frames D += (how
// far their maps disagree over their elements). So one distance d at a reference time buys
// the budget K = d + S_a + S_b + D_fg: at any later time the distance is at least K - S_a -
// S_b - D_fg (S, D then), certified without recomputing it. (2) The list holds every pair
// that was within G at the reference positions; while no vertex has strayed more than h
// from where its frame's pose since the reference puts it and no two frames' poses
// disagree by more than W (far frames: what separated them), a pair not in the list is
// farther than (1 - kUMax) G - 2h - W, more than any test needs; a cloth's vertex past h
// may instead have its reference point taken afresh (a local re-reference: its elements'
// new pairs listed). docs/PHYSICS.md has the arguments in full.
//
// [owner thread] Owned by World::Impl; no globals. Allocates only when a rebuild or a
// local re-reference needs more room than any before.
#pragma once

#include <algorithm>
#include <cmath>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace sb::core::physics {

class PairCache {
 public:
  struct Elem {  // a triangle (n = 3) or a segment (n = 2), global vertex indices
    uint32_t v[3];
    uint8_t n;
    uint32_t body;
  };
  using Positions = std::vector<glm::dvec4>;
  using PairList = std::vector<std::pair<uint32_t, uint32_t>>;
  struct Candidate {
    uint32_t a, b;
    double lb;  // a lower bound of their distance (adjacent: of the features tested) at x
  };
  using CandidateList = std::vector<Candidate>;
  // y -> m + Q (y - c): a frame's rigid motion since a reference (Q orthogonal up to
  // rounding, which the checks measure).
  struct Pose {
    glm::dvec4 m{0}, c{0};
    glm::dmat4 Q{1.0};
    glm::dvec4 operator()(const glm::dvec4& y) const { return m + Q * (y - c); }
  };

  explicit PairCache(double thickness = 0.01) : delta_(thickness) {}
  // A new thickness rebuilds the lists and budgets at the next query (they were sized for
  // the old one: a larger one would leave pairs within it unlisted or certified).
  void set_thickness(double delta) {
    if (delta != delta_) {
      built_ = valid_ = budgets_ = false;
      stash_step_ = UINT64_MAX;  // nor may the safety pass reuse a scan made for the old one
    }
    delta_ = delta;
  }
  // A body's vertices [v0, v0 + vn) and elements (appended, global indices). Fixed bodies
  // never move; a self-colliding body's non-adjacent elements make pairs, and its
  // elements sharing a vertex make "adjacent" pairs (contacts of their other features).
  void add_body(bool movable, bool self_colliding, double self_delta, uint32_t v0, uint32_t vn,
                const std::vector<Elem>& elems, const Positions& x);

  // Pairs the contact sweep must look at now (x: the current proposal, x0: the valid
  // state at the step's start): those whose budget does not show them farther than their
  // avoidance distance + delta / 2 (the slack for pushes during a sweep). Rebuilds the list first if it no longer covers x.
  const CandidateList& contact_pairs(const Positions& x0, const Positions& x);
  // How far element e's vertices moved since the last contact_pairs (pushes of the sweep).
  double moved(uint32_t e, const Positions& x) const;
  // Non-adjacent pairs whose budget does not certify them over the whole step x0 -> x
  // (distance > delta_pair / 4 throughout): the safety pass tests these exactly. Every
  // pair not returned, listed or not, is certified. Rebuilds first if needed.
  const PairList& uncertified(const Positions& x0, const Positions& x);
  // Whether the list covers the step as the last uncertified() saw it: a pass that
  // changed nothing asks whether it may stop.
  bool covers() const;
  // The step the last uncertified() saw is final: accumulate path lengths and translations.
  void commit();

  // The cheap lower bound that a pair of elements sharing a vertex takes its budget from at
  // a look, before their exact distance: of the least distance among the features the
  // contact sweep tests for them (a vertex of one not in the other against the other, edges
  // with no common end), at positions x, when it is at least `want` (it stops below want,
  // with a value that only says it could not show that).
  static double adjacent_feature_bound(const Positions& x, const Elem& a, const Elem& b, double want);

  size_t pair_count() const { return pairs_.size() + adjacent_.size(); }
  uint64_t rebuilds() const { return rebuilds_; }
  // Local re-references of a cloth's own list (the reference points of vertices past their
  // skin taken afresh, their elements' new pairs listed) that stood in for a rebuild.
  uint64_t rereferences() const { return rereferences_; }
  // Work since construction (for benchmarks): pairs looked at (past a budget), exact
  // distances taken (tightenings), pairs handed to the contact sweep and to the safety pass.
  struct Counters {
    uint64_t visited = 0, tightened = 0, candidates = 0, uncertified = 0;
  };
  const Counters& counters() const { return counters_; }

 private:
  struct Body {
    bool movable, self;
    double self_delta;
    uint32_t v0, vn;
    uint32_t e0 = 0, en = 0;  // its elements [e0, e0 + en)
    uint32_t f0 = 0, fn = 1;  // its frames [f0, f0 + fn)
    // This body's own pairs (self-colliding): where they lie in pairs_, their reference.
    uint32_t off = 0, len = 0;
    double h_self = 0, W_self = 0;
    double rho_self = 0;  // how far a reference point may move from the rebuild's (rereference)
    bool self_valid = false;
    bool skin_fail = false;  // this motion(): a vertex past its skin (the rest held)
  };
  // A self-colliding body's grid at its list's last rebuild (collect's, over the reference
  // boxes then), kept for local re-references: the elements whose reference has changed
  // since (moved) are matched among themselves by cell, the others through the grid.
  // collect()'s grid over the 3D shadow: each element in the cell of its box's low corner,
  // the entries sorted by cell, and each cell's run found by open addressing.
  struct CellGrid {
    double cell = 0;
    glm::dvec4 o{0};  // the origin of cell (0, 0, 0)
    int bits = 0;     // the table has 2^bits slots
    std::vector<std::pair<uint64_t, uint32_t>> entries;  // (cell key, element), sorted
    std::vector<uint64_t> hkeys;                          // per slot: a cell key, UINT64_MAX if none
    std::vector<std::pair<uint32_t, uint32_t>> hrun;     // per slot: that cell's run in entries
    std::vector<std::array<double, 6>> box3;              // per entry: its element's shadow box
    // The cell index of coordinate q on the axis whose origin is org (within the key's 21 bits).
    uint64_t index(double q, double org) const {
      return uint64_t(std::clamp(std::floor((q - org) / cell), 0.0, double((1 << 21) - 1)));
    }
    static uint64_t key(uint64_t i, uint64_t j, uint64_t k) { return (i << 42) | (j << 21) | k; }
    void index_runs();                                  // hkeys and hrun from the sorted entries
    std::pair<uint32_t, uint32_t> run_of(uint64_t key) const;  // {0, 0}: an empty cell
  };
  struct RefBox {  // an element's box and centroid ball at its reference points
    glm::dvec4 lo, hi, c;
    double r;
  };
  struct SelfGrid {
    bool ok = false;
    double G = 0, G_in = 0, ext_max = 0;
    CellGrid grid;
    std::vector<uint32_t> big, moved;
    // Per element of the body (from its first): its RefBox at the rebuild, which stays its
    // RefBox while it is not in moved (its reference points are the rebuild's positions).
    std::vector<RefBox> rbox;
  };
  struct Frame {  // a set of one body's vertices whose best-fit rigid motion measures their motion
    uint32_t body = 0, count = 0;
    // This step: its vertices' means at x0 and x (T = c1 - c0), its best-fit rotation R
    // (x0 - c0 -> x - c1), u bounding 1 - the least singular value of (1 - t) I + t R on
    // [0, 1], r0 the largest distance to c0 of its elements' vertices at x0.
    glm::dvec4 c0{0}, c1{0}, T{0};
    glm::dmat4 R{1.0};
    double u = 0, r0 = 0;
    Pose self, inter;    // committed motion since the body's own list's reference, the one between bodies
    Pose self1, inter1;  // the same with this step's motion appended
    double q_self1 = 0, q_inter1 = 0;  // |Q - I|_F of those
    double r_self = 0, r_inter = 0;  // its elements' radius about the reference centre (pose.c)
    double P0 = 0;  // accumulated |T| (D's bound when there are many frames)
  };
  struct Pair {
    uint32_t a, b;
    double K;         // the budget (see the header comment)
    uint64_t tight;   // the step whose exact distance K holds (no second try that step)
    bool near = false;  // that exact distance was within the pair's avoidance distance
    bool self = false;  // of one body (its avoidance distance: edelta_ of its elements)
    bool watch = false;  // in watch_ (its own trigger), outside the budgets' split
    bool extra = false;  // listed by a local re-reference: watched (in no budget list) until a rebuild
    uint32_t tried = 0;  // watched: 1 + the step (low bits) of its last fresh bound, 0: none
  };

  // D of two frames (inline: every look at a pair asks for it).
  double d_of(uint32_t F, uint32_t G, bool committed) const {
    if (F == G) return 0;
    const size_t nf = frames_.size();
    if (nf <= kMatrixFrames) return (committed ? D0_ : D1_)[size_t(std::min(F, G)) * nf + std::max(F, G)];
    return d_of_many(F, G, committed);
  }
  double d_of_many(uint32_t F, uint32_t G, bool committed) const;  // many frames: from P0
  uint32_t patch(uint32_t v0, uint32_t vn, const Positions& x, uint32_t want);
  void fit_rotations(const Positions& x0, const Positions& x);  // each frame's R and u this step
  double step_drift(const Frame& f, const Frame& g) const;       // D's growth this step
  // The same for the listed pairs of frame pair g (frames a < c) only, from the balls at
  // x0 of their elements' vertices on each side.
  double group_drift(uint32_t a, uint32_t c, size_t g, const Positions& x0) const;
  static double pose_drift(const Pose& a, const Pose& b, double ra, double rb);
  double skin(const Positions& x, const Positions& ref, bool self, uint32_t b_only) const;
  // at0: at the committed poses (the step's start) instead of this step's (self lists only).
  uint8_t drift_sides(uint32_t a, uint32_t c, double allow, bool self, uint8_t prev, bool at0 = false);
  bool region_drift_side(uint32_t f, uint32_t g, double allow, const Body& b, bool at0 = false);
  void motion(const Positions& x0, const Positions& x);  // S1_, D1_, each frame's T, valid_
  void motion_pushed(const Positions& x0, const Positions& x, const std::vector<uint32_t>& moved);
  void rereference_or_invalidate(const Positions& x0, const Positions& x);  // their common end
  double step_S(uint32_t e, const Positions& x0, const Positions& x) const;  // S1_ of element e
  void rebuild(const Positions& x0, const Positions& x);
  bool rereference(uint32_t bi, const Positions& x0, const Positions& x);
  // A reference point: a vertex's own (its frame's) or, tagged kBorder, a border_ entry's.
  const glm::dvec4& ref_point(uint32_t code) const {
    return code & kBorder ? xref_border_[code & ~kBorder] : xref_self_[code];
  }
  static constexpr uint32_t kBorder = 0x80000000u;
  void settle(const Pair* old_begin, const Pair* old_end);
  double tighten(Pair& p, const Positions& x0, bool adjacent);
  double bound(const Pair& p) const;
  double pair_delta(const Pair& p) const { return p.self ? edelta_[p.a] : delta_; }
  // The contact sweep's threshold for a pair: its avoidance distance plus half of it, the
  // slack for the motion pushes add during a sweep (pushes between bodies are at most
  // delta / 2; those inside a cloth, at most its own avoidance distance / 2). A pair that
  // pushes from elsewhere bring closer still is seen at the next sweep's look; the safety
  // pass does not depend on it.
  double contact_threshold(const Pair& p) const { return 1.5 * pair_delta(p); }
  void init_budgets();
  double lam_group(uint32_t A, uint32_t B) const;
  void scan(const Positions& x0, const Positions& x, bool safety);
  Pair& pair_at(uint32_t i) { return i < adjacent_.size() ? adjacent_[i] : pairs_[i - adjacent_.size()]; }
  const Pair& pair_at(uint32_t i) const { return i < adjacent_.size() ? adjacent_[i] : pairs_[i - adjacent_.size()]; }
  void collect(const std::vector<uint32_t>& la, const std::vector<uint32_t>& lb, bool self, double G, double G_in,
               SelfGrid* keep = nullptr);
  double frame_gap(uint32_t f, uint32_t g) const;

  double delta_;
  std::vector<Elem> elems_;
  std::vector<Body> bodies_;
  std::vector<Frame> frames_;
  std::vector<double> edelta_;            // per element: its body's own avoidance distance
  std::vector<uint32_t> vframe_, eframe_;  // frame of each vertex, of each element (its first vertex's)
  std::vector<double> S0_, S1_;          // per element, committed / current
  std::vector<double> D0_, D1_;          // per frame pair (nf <= kMatrixFrames), accumulated |T_f - T_g|
  std::vector<double> allow_;            // per frame pair: the drift the lists tolerate
  std::vector<uint8_t> active_;          // per frame pair: pairs are listed across it (D kept)
  std::vector<double> off_;              // per vertex: this step's residual off its frame's motion
  // Vertices of an element whose frame is not theirs, with that frame: the lists' skin
  // checks them against it too (an element's points follow its own frame).
  std::vector<std::pair<uint32_t, uint32_t>> border_;
  // Per frame: its elements (those whose first vertex is its) and their vertices (CSR).
  std::vector<uint32_t> felem_start_, felem_, fvert_start_, fvert_;
  std::vector<double> vdrift_, vproj_;  // region_drift scratch, per vertex
  // Per frame pair (a < c): the sides whose drift test held at the committed state, at x
  // (bit 1: the disagreement of the poses bounded over a's region, bit 2: over c's).
  std::vector<uint8_t> sides_, sides1_;
  double eps_ = 0;                       // this step: the largest u of any frame
  std::vector<std::array<double, 26>> mom_;  // fit scratch: per frame sum y y^T (10), sum d y^T (16)
  Positions xref_, xref_self_;  // references of the list between bodies, of each body's own
  // Each body's own list: each border_ entry's reference point (its element's frame's), and
  // every vertex's position at the rebuild (a re-reference moves a point at most rho_self
  // from it).
  Positions xref_border_, xfull_;
  std::vector<std::array<uint32_t, 3>> ecref_;  // per element corner: its reference point's code
  std::vector<uint32_t> fvert_ref_;             // per fvert_ entry: its reference point's code
  std::vector<uint32_t> velem_start_, velem_;   // per vertex: its elements (CSR)
  std::vector<SelfGrid> grids_;                 // per body (self-colliding ones)
  std::vector<uint8_t> gfull_;   // per frame pair: D from the frames' balls (an extra pair is listed)
  std::vector<uint64_t> extra_keys_;  // (a << 32 | b) of the extra pairs, sorted
  std::vector<uint32_t> emark_, hot_;  // rereference scratch
  std::vector<uint8_t> emoved_;        // per element: in its body's grid's moved list
  std::vector<uint8_t> ftouch_;        // rereference scratch: per frame, a point of its region retaken
  std::vector<std::pair<uint64_t, uint32_t>> mv_;  // rereference scratch: moved elements by cell
  std::vector<RefBox> mbox_;  // and their boxes
  std::vector<uint32_t> pmark_;  // rereference scratch: the listed partners of the element matched, stamped
  uint32_t pstamp_ = 0;
  uint32_t emark_stamp_ = 0;
  uint64_t rereferences_ = 0;
  double h_ = 0, W_ = 0;
  bool built_ = false, valid_ = false, inter_valid_ = false;
  uint32_t inter_off_ = 0, inter_len_ = 0;
  uint64_t step_ = 0, rebuilds_ = 0;
  Counters counters_;
  std::vector<Pair> pairs_, adjacent_, fresh_, next_;  // pairs_: each body's own, then between bodies
  PairList out_, stash_;  // stash_: the safety pass's pairs as the last contact scan saw them
  uint64_t stash_step_ = UINT64_MAX;
  CandidateList out_c_;
  Positions xs_;  // x at the last scan (the step seen_step_)
  std::vector<uint32_t> moved_;  // the cache's vertices moved since the last scan of the step
  std::vector<uint8_t> vmoved_;  // motion_pushed scratch: per vertex, in moved_
  uint64_t seen_step_ = UINT64_MAX;
  // Budgets (see scan): per element, per frame pair; pair indices per element and per frame
  // pair (adjacent pairs first, then the others); a visit stamp per pair.
  bool budgets_ = false;
  std::vector<double> lam_e_, lam_g_;
  std::vector<uint32_t> elem_start_, elem_pairs_, group_start_, group_pairs_, fill_, always_, seen_;
  // Per frame pair g and side s (0: its lower frame's elements, 1: the higher's), the
  // vertices of the elements of that side in g's listed pairs: gvert_[gvert_start_[2 g + s]
  // ...).
  std::vector<uint32_t> gvert_start_, gvert_, gmark_;
  // Pairs with less slack than kWatch x their threshold: kept out of the budgets (an
  // element beside one stays cold), each with a trigger of its own instead: the slack it had
  // at its last look split into shares of its elements' S (ta, tb) and its frame pair's D
  // (tg; g is that D's index, kNoGroup inside one frame), so that it is certified while
  // S_a <= ta, S_b <= tb and D_g <= tg, and looked at when one of them grows past (every
  // scan when it had no slack).
  struct Watch {
    uint32_t i, a, b, g;
    double ta, tb, tg;
  };
  static constexpr uint32_t kNoGroup = UINT32_MAX;
  Watch watch_entry(uint32_t i) const;  // pair i with its trigger from its present slack
  std::vector<Watch> watch_;
  static constexpr double kWatch = 0.25;
  uint32_t stamp_ = 0;
  // Rebuild scratch.
  struct Box {
    glm::dvec4 lo, hi;
  };
  std::vector<Box> ebox_, bbox_, fbox_;
  Positions fball_, eball_;  // frame and element balls' centres and radii
  std::vector<double> fradius_, eradius_;
  std::vector<uint32_t> bucket_;
  std::vector<Pair> sorted_;
  std::vector<uint32_t> e_first_, la_, lb_, big_;
  CellGrid grid_;
  std::vector<uint32_t> lb_big_, cand_;
  std::vector<uint32_t> order_;
  static constexpr size_t kMatrixFrames = 128;
  static constexpr uint32_t kPatchVertices = 64;
  // The lists' room for rotation: a list is kept while every frame's interpolated motion
  // shrinks no distance by more than this fraction (G is grown by it); a step's fitted
  // rotation is used only while its u stays under half of it.
  static constexpr double kUMax = 0.01;
  // A cloth's own list's skin h, in delta (0.5 between bodies).
  static constexpr double kSelfSkin = 0.35;
  // Its drift allowance W between neighbouring patches, in delta: a cloth bending over a
  // body or hanging turns its patches against each other, and a drift past W rebuilds the
  // list, while a larger W lists more pairs across the patches' borders (G grows by it).
  static constexpr double kSelfDrift = 1.0;
};

}  // namespace sb::core::physics
