// A bounding-volume hierarchy over one body's elements (see body_bvh.h).
#include "core/physics/body_bvh.h"

#include <algorithm>
#include <limits>

namespace sb::core::physics {

namespace {

constexpr uint32_t kLeaf = 4;  // elements per leaf at most

BodyBvh::Box empty_box() {
  const double inf = std::numeric_limits<double>::infinity();
  return {glm::dvec4(inf), glm::dvec4(-inf)};
}
void grow(BodyBvh::Box& b, const BodyBvh::Box& e) {
  b.lo = glm::min(b.lo, e.lo);
  b.hi = glm::max(b.hi, e.hi);
}

}  // namespace

// Median split of order_[lo, hi) along the longest axis of its elements' centres; returns
// the first slot of the upper half.
uint32_t BodyBvh::split(std::vector<Box>& centres, uint32_t lo, uint32_t hi) {
  Box c = empty_box();
  for (uint32_t k = lo; k < hi; ++k) grow(c, centres[order_[k]]);
  const glm::dvec4 e = c.hi - c.lo;
  int axis = 0;
  for (int k = 1; k < 4; ++k)
    if (e[k] > e[axis]) axis = k;
  const uint32_t mid = lo + (hi - lo) / 2;
  std::nth_element(order_.begin() + lo, order_.begin() + mid, order_.begin() + hi, [&](uint32_t p, uint32_t q) {
    const double a = centres[p].lo[axis], b = centres[q].lo[axis];
    return a != b ? a < b : p < q;  // ties by id: the same tree on every run
  });
  return mid;
}

void BodyBvh::build(const std::vector<Box>& boxes) {
  n_ = boxes.size();
  nodes_.clear();
  order_.resize(n_);
  post_.clear();
  if (n_ == 0) {
    nodes_.push_back({empty_box(), 0, 0});
    leaf_boxes_.clear();
    return;
  }
  for (uint32_t i = 0; i < n_; ++i) order_[i] = i;
  std::vector<Box> centres(n_);
  for (uint32_t i = 0; i < n_; ++i) {
    const glm::dvec4 m = 0.5 * (boxes[i].lo + boxes[i].hi);
    centres[i] = {m, m};
  }
  // Nodes over slot ranges, breadth first; children of a node are adjacent.
  struct Range {
    uint32_t lo, hi;
  };
  std::vector<Range> ranges{{0, uint32_t(n_)}};
  nodes_.push_back({empty_box(), 0, 0});
  for (size_t k = 0; k < ranges.size(); ++k) {
    const Range r = ranges[k];
    if (r.hi - r.lo <= kLeaf) {
      nodes_[k].first = r.lo;
      nodes_[k].count = r.hi - r.lo;
      continue;
    }
    const uint32_t mid = split(centres, r.lo, r.hi);
    nodes_[k].first = uint32_t(nodes_.size());
    nodes_[k].count = 0;
    ranges.push_back({r.lo, mid});
    ranges.push_back({mid, r.hi});
    nodes_.push_back({empty_box(), 0, 0});
    nodes_.push_back({empty_box(), 0, 0});
  }
  // Breadth-first order has children after parents: the reverse visits children first.
  for (size_t k = nodes_.size(); k-- > 0;)
    if (nodes_[k].count == 0) post_.push_back(uint32_t(k));
  leaf_boxes_.resize(n_);
  refit(boxes);
}

void BodyBvh::refit(const std::vector<Box>& boxes) {
  if (n_ == 0) return;
  for (uint32_t k = 0; k < n_; ++k) leaf_boxes_[k] = boxes[order_[k]];
  for (Node& nd : nodes_) {
    if (nd.count == 0) continue;
    nd.box = empty_box();
    for (uint32_t k = nd.first; k < nd.first + nd.count; ++k) grow(nd.box, leaf_boxes_[k]);
  }
  for (uint32_t k : post_) {
    Node& nd = nodes_[k];
    nd.box = nodes_[nd.first].box;
    grow(nd.box, nodes_[nd.first + 1].box);
  }
}

}  // namespace sb::core::physics
