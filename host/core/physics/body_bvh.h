// A bounding-volume hierarchy over one body's elements, in a frame of the body's own: a
// rigid body's principal frame (its elements never change there, so the tree is built
// once), the world for a fixed body, the world again for a deformable one (then refitted
// before each use: same tree, new boxes). Two trees meet by carrying one's boxes into the
// other's frame by the rigid motion between the frames (a box of centre c and half
// extents h becomes centre M c + t, half extents |M| h: it contains the image of the
// box), so the pairs of elements of two bodies that may be within a distance d are
// found each step without a list kept between steps. docs/PHYSICS.md says why it is sound.
//
// [owner thread] No globals. build() allocates; refit() and near_pairs() do not once the
// caller's stack has grown to its need.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include <glm/glm.hpp>

namespace sb::core::physics {

class BodyBvh {
 public:
  struct Box {
    glm::dvec4 lo, hi;
  };
  // The rigid motion p -> M p + t from this tree's frame to the frame it is compared in.
  struct Carry {
    glm::dmat4 M{1.0};
    glm::dvec4 t{0};
    bool identity = true;
  };
  using Stack = std::vector<std::pair<uint32_t, uint32_t>>;

  // Elements 0..n-1 by their boxes in the tree's frame.
  void build(const std::vector<Box>& boxes);
  // The same elements' new boxes (same count): every node box recomputed bottom-up.
  void refit(const std::vector<Box>& boxes);
  size_t size() const { return n_; }
  bool empty() const { return n_ == 0; }
  // The root's box (every element inside), in the tree's frame.
  const Box& root() const { return nodes_.front().box; }

  // Every pair (i of a, j of b) whose element boxes, b's carried into a's frame by c, are
  // within d calls f(i, j), or f(i, j, gap) if f takes the boxes' gap too; pairs not
  // called are farther apart than d in a's frame (the carried boxes are widened for
  // rounding). The order is fixed by the trees: deterministic.
  template <class F>
  static void near_pairs(const BodyBvh& a, const BodyBvh& b, const Carry& c, double d, Stack& stack, F&& f) {
    near_pairs_memo(a, b, c, d, stack, nullptr, f);
  }
  // The same pairs in the same order, with each of b's node and leaf boxes carried at most
  // once (a traversal meets a node of b with many nodes of a): the scratch of `memo`
  // grows to b's size (then no allocation).
  struct CarryMemo {
    std::vector<Box> box;       // b's nodes, then its leaf slots (order_'s order)
    std::vector<uint8_t> done;  // whether box[k] holds this traversal's carried box
  };
  template <class F>
  static void near_pairs_memo(const BodyBvh& a, const BodyBvh& b, const Carry& c, double d, Stack& stack,
                              CarryMemo* memo, F&& f);
  // Every element i whose box is within d of the box q (in this tree's frame) calls f(i,
  // gap), in the tree's fixed order (a single element's re-listing: no second tree).
  // Returns the least gap of q to a node or element box that the query passed over
  // (beyond d; +infinity if none): every element not called is at least that far from q.
  template <class F>
  double near_box(const Box& q, double d, Stack& stack, F&& f) const;

 private:
  struct Node {
    Box box;
    uint32_t first;  // leaf: first slot of order_; inner: left child (the right is first + 1)
    uint32_t count;  // leaf: elements; inner: 0
  };
  uint32_t split(std::vector<Box>& centres, uint32_t lo, uint32_t hi);
  static Box carried(const Box& b, const Carry& c, const glm::dmat4& absM, double eps);

  size_t n_ = 0;
  std::vector<Node> nodes_;
  std::vector<uint32_t> order_;  // element ids, leaf by leaf
  std::vector<Box> leaf_boxes_;  // element boxes in order_'s order
  std::vector<uint32_t> post_;   // inner nodes, children before parents (refit order)
};

// Distance between two boxes (0 when they overlap): a lower bound of the distance between
// anything inside one and anything inside the other.
inline double box_gap(const BodyBvh::Box& a, const BodyBvh::Box& b) {
  const glm::dvec4 g = glm::max(glm::max(a.lo - b.hi, b.lo - a.hi), glm::dvec4(0));
  return glm::length(g);
}

inline BodyBvh::Box BodyBvh::carried(const Box& b, const Carry& c, const glm::dmat4& absM, double eps) {
  if (c.identity) return b;
  const glm::dvec4 mid = 0.5 * (b.lo + b.hi), half = 0.5 * (b.hi - b.lo);
  const glm::dvec4 m = c.M * mid + c.t, h = absM * half + glm::dvec4(eps);
  return {m - h, m + h};
}

template <class F>
void BodyBvh::near_pairs_memo(const BodyBvh& a, const BodyBvh& b, const Carry& c, double d, Stack& stack,
                              CarryMemo* memo, F&& f) {
  if (a.empty() || b.empty()) return;
  glm::dmat4 absM(0.0);
  double scale = 1;
  if (!c.identity) {
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) absM[i][j] = std::abs(c.M[i][j]);
    const Box& r = b.root();
    for (int k = 0; k < 4; ++k)
      scale = std::max({scale, std::abs(c.t[k]), std::abs(r.lo[k]), std::abs(r.hi[k])});
  }
  // Rounding of M p + t: a few ulps of the magnitudes involved, widened generously.
  const double eps = c.identity ? 0.0 : 1e-12 * scale;
  constexpr uint32_t kHoist = 16;  // leaves are smaller (body_bvh.cpp)
  Box cb[kHoist];
  const size_t nn = b.nodes_.size();
  if (memo) {
    memo->box.resize(nn + b.n_);
    memo->done.assign(nn + b.n_, 0);
  }
  // b's node (k < nn) or leaf slot (k - nn) carried: from the memo when there is one.
  auto carry = [&](size_t k, const Box& box) -> Box {
    if (!memo) return carried(box, c, absM, eps);
    if (!memo->done[k]) {
      memo->done[k] = 1;
      memo->box[k] = carried(box, c, absM, eps);
    }
    return memo->box[k];
  };
  stack.clear();
  stack.push_back({0, 0});
  while (!stack.empty()) {
    const auto [ia, ib] = stack.back();
    stack.pop_back();
    const Node& na = a.nodes_[ia];
    const Node& nb = b.nodes_[ib];
    const Box bb = carry(ib, nb.box);
    if (box_gap(na.box, bb) > d) continue;
    if (na.count && nb.count && nb.count <= kHoist) {
      // b's leaf boxes carried once for the whole leaf of a (the same values).
      for (uint32_t q = 0; q < nb.count; ++q) cb[q] = carry(nn + nb.first + q, b.leaf_boxes_[nb.first + q]);
      for (uint32_t p = na.first; p < na.first + na.count; ++p)
        for (uint32_t q = 0; q < nb.count; ++q) {
          if (const double g = box_gap(a.leaf_boxes_[p], cb[q]); g <= d) {
            if constexpr (std::is_invocable_v<F, uint32_t, uint32_t, double>)
              f(a.order_[p], b.order_[nb.first + q], g);
            else
              f(a.order_[p], b.order_[nb.first + q]);
          }
        }
      continue;
    }
    if (na.count && nb.count) {
      for (uint32_t p = na.first; p < na.first + na.count; ++p)
        for (uint32_t q = nb.first; q < nb.first + nb.count; ++q)
          if (const double g = box_gap(a.leaf_boxes_[p], carry(nn + q, b.leaf_boxes_[q])); g <= d) {
            if constexpr (std::is_invocable_v<F, uint32_t, uint32_t, double>)
              f(a.order_[p], b.order_[q], g);
            else
              f(a.order_[p], b.order_[q]);
          }
      continue;
    }
    // Descend the larger inner node (a leaf is never split).
    const glm::dvec4 ea = na.box.hi - na.box.lo, eb = nb.box.hi - nb.box.lo;
    const double sa = ea.x + ea.y + ea.z + ea.w, sb = eb.x + eb.y + eb.z + eb.w;
    if (nb.count || (!na.count && sa >= sb)) {
      stack.push_back({na.first + 1, ib});
      stack.push_back({na.first, ib});
    } else {
      stack.push_back({ia, nb.first + 1});
      stack.push_back({ia, nb.first});
    }
  }
}

template <class F>
double BodyBvh::near_box(const Box& q, double d, Stack& stack, F&& f) const {
  double passed = std::numeric_limits<double>::infinity();
  if (empty()) return passed;
  stack.clear();
  stack.push_back({0, 0});
  while (!stack.empty()) {
    const uint32_t k = stack.back().first;
    stack.pop_back();
    const Node& nd = nodes_[k];
    if (const double g = box_gap(nd.box, q); g > d) {
      passed = std::min(passed, g);
      continue;
    }
    if (nd.count) {
      for (uint32_t p = nd.first; p < nd.first + nd.count; ++p) {
        const double g = box_gap(leaf_boxes_[p], q);
        if (g <= d)
          f(order_[p], g);
        else
          passed = std::min(passed, g);
      }
      continue;
    }
    stack.push_back({nd.first + 1, 0});
    stack.push_back({nd.first, 0});
  }
  return passed;
}

// The element pairs of two bodies kept between queries (docs/PHYSICS.md, "Kept pairs"):
// every pair whose distance at a reference state was at most reach(), each with a key k
// such that its distance at any later state is at least k - m, m a bound of how far its
// points moved relative to each other since the reference (the caller's: the rigid motion
// between the frames, or a deformable side's vertex displacements in the other's frame).
// A pair not listed is farther than reach() - m. Keys only grow (tighten): a distance d
// measured at a state whose motion bound was m' gives k = d - m' (through the reference,
// by the triangle inequality). Entries are in a fixed order, so iteration is deterministic.
//
// [owner thread] rebuild() allocates (its vector grows to the largest list seen).
class KeptPairs {
 public:
  struct Entry {
    uint32_t i, j;    // i of the tree a, j of the tree b of the last rebuild()
    double k;         // distance now >= k - (motion since the reference)
    double ke;        // distance now >= ke - (motion since the caller's state `epoch`)
    uint32_t epoch;   // the caller's: a recent state it remembers (k alone after that)
    uint32_t jn;      // j's place in near() (per-element data of the list's few elements)
  };
  // Lists every pair (i, j) that the traversal of a and b (b carried by c) reports within
  // far + margin (far >= reach) and whose lower bound lb(i, j, g) (at the reference state,
  // the caller's) is at most reach, with k = ke = lb - margin at `epoch` (the reference);
  // in order of (i, j), or (j, i) when by_j. near(): the elements j of b with a reported
  // pair whose bound is at most far, in increasing order: every other element of b was
  // farther than far from all of a at the reference. near_reach()[n], for near()[n] = j:
  // max(reach, min(far, the least bound of j's pairs) - margin), a distance that every
  // unlisted pair of j exceeded at the reference (a near element whose pairs all lay
  // beyond reach may move further before its unlisted pairs come within a query's need).
  // lb must never exceed the pair's distance at the reference (within margin's rounding);
  // g is the carried boxes' gap less margin (a lower bound it may return as it is).
  template <class LB>
  void rebuild(const BodyBvh& a, const BodyBvh& b, const BodyBvh::Carry& c, double reach, double far,
               double margin, bool by_j, uint32_t epoch, BodyBvh::Stack& stack, LB&& lb);
  const std::vector<uint32_t>& near() const { return near_; }
  const std::vector<double>& near_reach() const { return near_reach_; }
  double far() const { return far_; }
  void invalidate() { valid_ = false; }
  bool valid() const { return valid_; }
  double reach() const { return reach_; }
  // Whether every pair within `need` now is listed, given the largest motion bound m of any
  // pair (every point's) since the reference: reach - m >= need.
  bool covers(double m, double need) const { return valid_ && reach_ - m >= need; }
  std::vector<Entry>& entries() { return entries_; }
  const std::vector<Entry>& entries() const { return entries_; }

  // A deformable side's list, built and kept element by element, each element at a
  // reference of its own (docs/PHYSICS.md, "Re-listing a deformable body's elements"):
  // start_local(n), n elements on that side, lists nothing (each element's reach 0, so the
  // first covers test re-lists them all). elem_reach()[e], per element e of that side:
  // every pair of e that is not listed was farther than it at e's reference.
  void start_local(size_t n) {
    entries_.clear();
    near_.clear();
    near_reach_.clear();
    elem_reach_.assign(n, 0.0);
    reach_ = far_ = 0;
    valid_ = true;
  }
  const std::vector<double>& elem_reach() const { return elem_reach_; }
  // The entries of each element e of `elems` (increasing; elements of tree a when d_is_a,
  // else of b; the other tree is s) replaced by its pairs that s's box query (s.near_box of
  // box(e), e's box in s's frame widened for rounding by the caller, within far + margin)
  // reports with a lower bound lb(i, j, g) <= reach (i of a, j of b; g the boxes' gap less
  // margin), keyed lb - margin at `epoch`; elem_reach()[e] becomes max(reach, l - margin),
  // l the least of the unlisted pairs' bounds and of the gaps the query passed over (every
  // unlisted pair was at least l away), at e's new reference (the caller's state now).
  // The list keeps its order (by (i, j), or (j, i) when by_j). old_of()[n], for entry
  // n of the new list: its place in the old one, or UINT32_MAX for a re-listed element's
  // (the caller's per-entry data follows it). near() and near_reach() stay the rebuild's
  // (a rigid G's; a deformable side's list does not use them), as does Entry::jn.
  template <class Q, class LB>
  void relist(const BodyBvh& s, bool d_is_a, bool by_j, const std::vector<uint32_t>& elems, Q&& box, double reach,
              double far, double margin, uint32_t epoch, BodyBvh::Stack& stack, LB&& lb);
  const std::vector<uint32_t>& old_of() const { return old_of_; }

  // How far any point within `radius` of the origin of b's frame can have moved, in a's
  // frame, between carry `ref` and carry `now`: |(M - M_ref) p + (t - t_ref)| <=
  // ||M - M_ref||_F radius + |t - t_ref| (the Frobenius norm bounds the spectral one).
  static double carry_motion(const BodyBvh::Carry& now, const BodyBvh::Carry& ref, double radius) {
    double f = 0;
    for (int i = 0; i < 4; ++i) {
      const glm::dvec4 d = now.M[i] - ref.M[i];
      f += glm::dot(d, d);
    }
    return std::sqrt(f) * radius + glm::length(now.t - ref.t);
  }
  // An upper bound of |D|_2, the largest singular value: with A = D^T D (eigenvalues s_i^2),
  // |A^2|_F^2 = trace(A^4) = sum s_i^8 >= s_max^8, so |A^2|_F^(1/4) >= s_max, within a
  // factor 4^(1/8) < 1.19 of it and never above the Frobenius norm (D is scaled by its
  // largest entry first, so nothing underflows; 1 + 1e-12 covers the rounding).
  static double norm2_bound(const glm::dmat4& D) {
    double s = 0;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) s = std::max(s, std::abs(D[i][j]));
    if (!(s > 0)) return 0;
    const glm::dmat4 E = D * (1.0 / s);
    const glm::dmat4 A = glm::transpose(E) * E;
    const glm::dmat4 B = A * A;
    double f = 0;
    for (int i = 0; i < 4; ++i) f += glm::dot(B[i], B[i]);
    return s * std::sqrt(std::sqrt(std::sqrt(f))) * (1 + 1e-12);
  }
  // An upper bound of element_motion(dM, dt, dm, o, rho) for every element with |o| + rho
  // <= radius: |dM o + dt| + dm rho <= dm (|o| + rho) + |dt|, widened by 1e-12 of itself
  // so that it stays above the elements' bounds as computed.
  static double elements_motion(const glm::dvec4& dt, double dm, double radius) {
    return (dm * radius + glm::length(dt)) * (1 + 1e-12);
  }
  // How far any vertex x = c + R r (|r| <= r_max) of a rigid body moves between poses (c0,
  // R0) and (c1, R1), as computed (x0 and x1 each rounded): |x1 - x0| <= |c1 - c0| +
  // |R1 - R0|_2 r_max, widened by 1e-12 of itself and of the magnitudes for the rounding.
  static double pose_motion(const glm::dvec4& c0, const glm::dmat4& R0, const glm::dvec4& c1, const glm::dmat4& R1,
                            double r_max) {
    const double d = glm::length(c1 - c0) + norm2_bound(R1 - R0) * r_max;
    return d * (1 + 1e-12) + 1e-12 * (1 + glm::length(c0) + glm::length(c1) + 2 * r_max);
  }
  // How far any point o + u (|u| <= rho) can have moved under the change p -> p + dM p + dt,
  // with dm >= |dM|_2: |dM o + dt| + dm rho.
  static double element_motion(const glm::dmat4& dM, const glm::dvec4& dt, double dm, const glm::dvec4& o,
                               double rho) {
    // Written out: called for every kept pair at every query.
    const double x = dM[0].x * o.x + dM[1].x * o.y + dM[2].x * o.z + dM[3].x * o.w + dt.x;
    const double y = dM[0].y * o.x + dM[1].y * o.y + dM[2].y * o.z + dM[3].y * o.w + dt.y;
    const double z = dM[0].z * o.x + dM[1].z * o.y + dM[2].z * o.z + dM[3].z * o.w + dt.z;
    const double w = dM[0].w * o.x + dM[1].w * o.y + dM[2].w * o.z + dM[3].w * o.w + dt.w;
    return std::sqrt(x * x + y * y + z * z + w * w) + dm * rho;
  }

 private:
  // entries_ in the order of (first(q), second(q)), first(q) < n1, second(q) < n2.
  template <class First, class Second>
  void sort_entries(size_t n1, size_t n2, First first, Second second);

  std::vector<Entry> entries_;
  std::vector<uint32_t> near_;
  std::vector<double> near_reach_;
  std::vector<uint32_t> seen_;  // scratch: per element of b, whether it is near (then its place in near_)
  std::vector<double> least_;  // scratch: per element of b, the least bound of its pairs
  std::vector<uint32_t> count_;  // scratch of sort_entries(): per key, where its run starts
  std::vector<Entry> sorted_;    // and the entries by their second key
  BodyBvh::CarryMemo memo_;    // scratch: b's boxes carried in the traversal
  std::vector<double> elem_reach_;
  std::vector<uint8_t> marked_;  // scratch of relist(): per element of the deformable side
  std::vector<Entry> fresh_;     // and its new entries
  std::vector<uint32_t> old_of_;
  double reach_ = 0, far_ = 0;
  bool valid_ = false;
};

template <class LB>
void KeptPairs::rebuild(const BodyBvh& a, const BodyBvh& b, const BodyBvh::Carry& c, double reach, double far,
                        double margin, bool by_j, uint32_t epoch, BodyBvh::Stack& stack, LB&& lb) {
  entries_.clear();
  near_.clear();
  near_reach_.clear();
  seen_.assign(b.size(), 0);
  least_.assign(b.size(), std::max(far, reach));
  reach_ = reach;
  far_ = std::max(far, reach);
  valid_ = true;
  BodyBvh::near_pairs_memo(a, b, c, far_ + margin, stack, &memo_, [&](uint32_t i, uint32_t j, double gap) {
    // The carried boxes' gap (widened for rounding) is a bound too: lb only within reach.
    const double g = gap - margin;
    const double l = g > reach ? g : lb(i, j, g);
    if (l <= reach) entries_.push_back({i, j, l - margin, l - margin, epoch, 0});
    if (l <= far_) {
      seen_[j] = 1;
      least_[j] = std::min(least_[j], l);
    }
  });
  for (uint32_t j = 0; j < seen_.size(); ++j)
    if (seen_[j]) {
      seen_[j] = uint32_t(near_.size());
      near_.push_back(j);
      near_reach_.push_back(std::max(reach_, std::min(far_, least_[j]) - margin));
    }
  // Every entry's j is near (its bound is at most reach <= far).
  for (Entry& q : entries_) q.jn = seen_[q.j];
  if (by_j)
    sort_entries(b.size(), a.size(), [](const Entry& q) { return q.j; }, [](const Entry& q) { return q.i; });
  else
    sort_entries(a.size(), b.size(), [](const Entry& q) { return q.i; }, [](const Entry& q) { return q.j; });
}

template <class Q, class LB>
void KeptPairs::relist(const BodyBvh& s, bool d_is_a, bool by_j, const std::vector<uint32_t>& elems, Q&& box,
                       double reach, double far, double margin, uint32_t epoch, BodyBvh::Stack& stack, LB&& lb) {
  marked_.assign(elem_reach_.size(), 0);
  fresh_.clear();
  far = std::max(far, reach);
  for (const uint32_t e : elems) {
    marked_[e] = 1;
    double least = std::numeric_limits<double>::infinity();
    const double passed = s.near_box(box(e), far + margin, stack, [&](uint32_t o, double gap) {
      const uint32_t i = d_is_a ? e : o, j = d_is_a ? o : e;
      const double g = gap - margin;
      const double l = g > reach ? g : lb(i, j, g);
      if (l <= reach)
        fresh_.push_back({i, j, l - margin, l - margin, epoch, 0});
      else
        least = std::min(least, l);
    });
    elem_reach_[e] = std::max(reach, std::min(least, passed - margin) - margin);
  }
  auto key = [by_j](const Entry& q) { return by_j ? (uint64_t(q.j) << 32 | q.i) : (uint64_t(q.i) << 32 | q.j); };
  std::sort(fresh_.begin(), fresh_.end(), [&](const Entry& p, const Entry& q) { return key(p) < key(q); });
  // One merge of the old list's kept entries with the fresh ones (the pairs are distinct).
  sorted_.clear();
  old_of_.clear();
  size_t f = 0;
  for (uint32_t n = 0; n < entries_.size(); ++n) {
    const Entry& q = entries_[n];
    if (marked_[d_is_a ? q.i : q.j]) continue;
    while (f < fresh_.size() && key(fresh_[f]) < key(q)) {
      sorted_.push_back(fresh_[f++]);
      old_of_.push_back(UINT32_MAX);
    }
    sorted_.push_back(q);
    old_of_.push_back(n);
  }
  for (; f < fresh_.size(); ++f) {
    sorted_.push_back(fresh_[f]);
    old_of_.push_back(UINT32_MAX);
  }
  entries_.swap(sorted_);
}

// The pairs are distinct, so this order is the only one: two stable counting sorts (a
// radix sort), by the second key, then by the first (a tree's element numbers, below n2
// and n1).
template <class First, class Second>
void KeptPairs::sort_entries(size_t n1, size_t n2, First first, Second second) {
  auto by = [this](const std::vector<Entry>& from, std::vector<Entry>& to, size_t n, auto key) {
    count_.assign(n + 1, 0);
    for (const Entry& q : from) ++count_[key(q) + 1];
    for (size_t k = 1; k <= n; ++k) count_[k] += count_[k - 1];
    to.resize(from.size());
    for (const Entry& q : from) to[count_[key(q)]++] = q;
  };
  by(entries_, sorted_, n2, second);
  by(sorted_, entries_, n1, first);
}

}  // namespace sb::core::physics
