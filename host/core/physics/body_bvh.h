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
  // within d calls f(i, j); pairs not called are farther apart than d in a's frame (the
  // carried boxes are widened for rounding). The order is fixed by the trees: deterministic.
  template <class F>
  static void near_pairs(const BodyBvh& a, const BodyBvh& b, const Carry& c, double d, Stack& stack, F&& f);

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
void BodyBvh::near_pairs(const BodyBvh& a, const BodyBvh& b, const Carry& c, double d, Stack& stack, F&& f) {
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
  stack.clear();
  stack.push_back({0, 0});
  while (!stack.empty()) {
    const auto [ia, ib] = stack.back();
    stack.pop_back();
    const Node& na = a.nodes_[ia];
    const Node& nb = b.nodes_[ib];
    const Box bb = carried(nb.box, c, absM, eps);
    if (box_gap(na.box, bb) > d) continue;
    if (na.count && nb.count) {
      for (uint32_t p = na.first; p < na.first + na.count; ++p)
        for (uint32_t q = nb.first; q < nb.first + nb.count; ++q)
          if (box_gap(a.leaf_boxes_[p], carried(b.leaf_boxes_[q], c, absM, eps)) <= d) f(a.order_[p], b.order_[q]);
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

}  // namespace sb::core::physics
