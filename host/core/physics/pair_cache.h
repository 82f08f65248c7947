// Candidate element pairs kept between steps, with certified distance budgets (the World's
// broad phase and the fast path of its safety pass; docs/PHYSICS.md explains why it is sound).
//
// Two facts carry everything. (1) A pair's distance changes no faster than the motion of
// its vertices relative to each other, and that relative motion is bounded by each
// vertex's accumulated path length measured against its body's mean translation (S, per
// vertex) plus the accumulated relative translation of the two bodies (D, per body pair).
// So one distance d at a reference time buys the budget K = d + Smin_a + Smin_b + D_ab:
// at any later time the distance is at least K - Smax_a - Smax_b - D_ab, certified without
// recomputing it. (2) The list holds every pair that was within G at the reference
// positions; while no vertex has strayed more than h from its reference (after removing
// its body's translation) and no two bodies drifted more than W apart, a pair not in the
// list is farther than G - 2h - W, more than any test needs.
//
// [owner thread] Owned by World::Impl; no globals. Allocates only when a rebuild needs
// more room than any before.
#pragma once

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

  explicit PairCache(double thickness = 0.01) : delta_(thickness) {}
  void set_thickness(double delta) { delta_ = delta; }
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

  size_t pair_count() const { return pairs_.size() + adjacent_.size(); }
  uint64_t rebuilds() const { return rebuilds_; }

 private:
  struct Body {
    bool movable, self;
    double self_delta;
    uint32_t v0, vn;
    glm::dvec4 C0{0}, Cref{0}, T{0};  // accumulated translation, at the reference, this step's
    double P0 = 0;                     // accumulated |T| (D's bound when there are many bodies)
    // This body's own pairs (self-colliding): where they lie in pairs_, their reference.
    uint32_t off = 0, len = 0;
    glm::dvec4 Cref_self{0};
    double h_self = 0;
    bool self_valid = false;
  };
  struct Pair {
    uint32_t a, b;
    double K;         // the budget (see the header comment)
    uint64_t tight;   // the step whose exact distance K holds (no second try that step)
    bool near = false;  // that exact distance was within the pair's avoidance distance
  };

  double pair_delta(const Elem& a, const Elem& b) const {
    return a.body == b.body ? bodies_[a.body].self_delta : delta_;
  }
  double d_of(uint32_t A, uint32_t B, bool committed) const;
  void motion(const Positions& x0, const Positions& x);  // S1_, Smax1_, D1_, each body's T, valid_
  void rebuild(const Positions& x0, const Positions& x);
  void settle(const Pair* old_begin, const Pair* old_end);
  double tighten(Pair& p, const Positions& x0, bool adjacent);
  double smin0(const Elem& e) const;
  double bound(const Pair& p) const;
  double contact_threshold(const Pair& p) const;
  void init_budgets();
  double lam_group(uint32_t A, uint32_t B) const;
  void scan(const Positions& x0, const Positions& x, bool safety);
  Pair& pair_at(uint32_t i) { return i < adjacent_.size() ? adjacent_[i] : pairs_[i - adjacent_.size()]; }
  const Pair& pair_at(uint32_t i) const { return i < adjacent_.size() ? adjacent_[i] : pairs_[i - adjacent_.size()]; }
  void collect(const std::vector<uint32_t>& la, const std::vector<uint32_t>& lb, bool self, double G,
               const Positions& x0);

  double delta_;
  std::vector<Elem> elems_;
  std::vector<Body> bodies_;
  std::vector<uint32_t> body_of_;
  std::vector<double> S0_, S1_, Smax1_;  // per vertex committed / current, per element current max
  std::vector<double> D0_, D1_;          // per body pair (nb <= kMatrixBodies), accumulated |T_a - T_b|
  std::vector<double> allow_;            // per body pair: the drift the list tolerates
  Positions xref_, xref_self_;  // references of the list between bodies, of each body's own
  double h_ = 0, W_ = 0;
  bool built_ = false, valid_ = false, inter_valid_ = false;
  uint32_t inter_off_ = 0, inter_len_ = 0;
  uint64_t step_ = 0, rebuilds_ = 0;
  std::vector<Pair> pairs_, adjacent_, fresh_, next_;  // pairs_: each body's own, then between bodies
  PairList out_;
  CandidateList out_c_;
  Positions xs_;  // x at the last scan (the step seen_step_)
  uint64_t seen_step_ = UINT64_MAX;
  // Budgets (see scan): per element, per body pair; pair indices per element and per body
  // pair (adjacent pairs first, then the others); a visit stamp per pair.
  bool budgets_ = false;
  std::vector<double> lam_e_, lam_g_;
  std::vector<uint32_t> elem_start_, elem_pairs_, group_start_, group_pairs_, fill_, always_, seen_;
  uint32_t stamp_ = 0;
  // Rebuild scratch.
  struct Box {
    glm::dvec4 lo, hi;
  };
  std::vector<Box> ebox_, bbox_;
  std::vector<uint32_t> e_first_, la_, lb_, big_;
  std::vector<std::pair<uint64_t, uint32_t>> entries_;
  static constexpr size_t kMatrixBodies = 128;
};

}  // namespace sb::core::physics
