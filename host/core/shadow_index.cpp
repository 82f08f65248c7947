// Shadow index: Morton-sorted 4D BVH and triangle adjacency (see shadow_index.h).
//
// Index: [SECTION] Sorting by key  [SECTION] BVH build  [SECTION] Adjacency
//        [SECTION] Cache  [SECTION] Projection and primitives  [SECTION] Traversal
#include "shadow_index.h"

#include <closest_point.h>

#include "radix_sort.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>
#include <type_traits>
#include <unordered_map>

#if defined(__SSE2__)
#include <emmintrin.h>
#include <xmmintrin.h>
#endif

namespace sb::core {

// [SECTION] Recycled memory

namespace {

// Arrays of indexes that died, kept for the next build (oldest dropped beyond the cap).
// Only large ones (a small mesh's fresh pages are few). Never destroyed: indexes in static
// caches may die after it would.
constexpr size_t kRecycleMinBytes = size_t(1) << 20;

class Recycled {
 public:
  template <class T>
  std::vector<T> take(size_t n) {
    std::vector<T> v;
    if (n * sizeof(T) >= kRecycleMinBytes) {
      std::lock_guard lock(mutex_);
      auto& list = lists<T>();
      size_t best = list.size();
      for (size_t i = 0; i < list.size(); ++i)
        if (list[i].capacity() >= n && (best == list.size() || list[i].capacity() < list[best].capacity())) best = i;
      if (best < list.size()) {
        v = std::move(list[best]);
        list.erase(list.begin() + ptrdiff_t(best));
        bytes_ -= v.capacity() * sizeof(T);
        v.clear();
      }
    }
    v.reserve(n);
    return v;
  }
  template <class T>
  void give(std::vector<T>&& v) {
    const size_t b = v.capacity() * sizeof(T);
    if (b < kRecycleMinBytes || b > kRecycledBytesMax) return;
    std::lock_guard lock(mutex_);
    make_room(b);
    bytes_ += b;
    lists<T>().push_back(std::move(v));
  }
  // A float array as a Bvh4's boxf, going back here when its last holder lets go.
  std::shared_ptr<float[]> take_floats(size_t n) {
    float* p = nullptr;
    size_t got = n;
    if (n * sizeof(float) >= kRecycleMinBytes) {
      std::lock_guard lock(mutex_);
      size_t best = floats_.size();
      for (size_t i = 0; i < floats_.size(); ++i)
        if (floats_[i].second >= n && (best == floats_.size() || floats_[i].second < floats_[best].second)) best = i;
      if (best < floats_.size()) {
        p = floats_[best].first, got = floats_[best].second;
        floats_.erase(floats_.begin() + ptrdiff_t(best));
        bytes_ -= got * sizeof(float);
      }
    }
    if (!p) p = new float[n];
    if (got * sizeof(float) < kRecycleMinBytes) return std::shared_ptr<float[]>(p, std::default_delete<float[]>());
    return std::shared_ptr<float[]>(p, [this, got](float* q) { give_floats(q, got); });
  }
  size_t bytes() {
    std::lock_guard lock(mutex_);
    return bytes_;
  }

 private:
  void give_floats(float* p, size_t n) {
    const size_t b = n * sizeof(float);
    if (b > kRecycledBytesMax) return delete[] p;
    std::lock_guard lock(mutex_);
    make_room(b);
    bytes_ += b;
    floats_.emplace_back(p, n);
  }
  // Drops the oldest arrays of each kind until b more bytes fit under the cap.
  void make_room(size_t b) {
    while (bytes_ + b > kRecycledBytesMax) {
      if (!floats_.empty()) {
        bytes_ -= floats_.front().second * sizeof(float);
        delete[] floats_.front().first;
        floats_.erase(floats_.begin());
      } else if (!drop_oldest(nodes_) && !drop_oldest(u32_) && !drop_oldest(u64_) && !drop_oldest(nb_)) {
        break;
      }
    }
  }
  template <class T>
  bool drop_oldest(std::vector<std::vector<T>>& list) {
    if (list.empty()) return false;
    bytes_ -= list.front().capacity() * sizeof(T);
    list.erase(list.begin());
    return true;
  }
  template <class T>
  std::vector<std::vector<T>>& lists() {
    if constexpr (std::is_same_v<T, BvhNode>) return nodes_;
    else if constexpr (std::is_same_v<T, uint32_t>) return u32_;
    else if constexpr (std::is_same_v<T, uint64_t>) return u64_;
    else return nb_;
  }
  std::mutex mutex_;
  size_t bytes_ = 0;
  std::vector<std::vector<BvhNode>> nodes_;
  std::vector<std::vector<uint32_t>> u32_;
  std::vector<std::vector<uint64_t>> u64_;
  std::vector<std::vector<glm::u32vec3>> nb_;
  std::vector<std::pair<float*, size_t>> floats_;
};

Recycled& recycled() {
  static Recycled* r = new Recycled;  // never destroyed (see above)
  return *r;
}

}  // namespace

Bvh4::~Bvh4() {
  recycled().give(std::move(nodes));
  recycled().give(std::move(order));
}

SurfaceIndex::~SurfaceIndex() { recycled().give(std::move(neighbors)); }

size_t recycled_index_bytes() { return recycled().bytes(); }

// [SECTION] Sorting by key

namespace {

// Sorts (key, value) pairs by key, stably. When keys have <= 40 bits and values < 2^24
// (every mesh the app makes), both travel packed in one 64-bit word: 8 bytes moved per
// pass instead of 16.
void sort_by_key(std::vector<uint64_t>& keys, std::vector<uint32_t>& values) {
  const size_t n = keys.size();
  if (n < 2) return;
  uint64_t all_or = 0;
  for (uint64_t k : keys) all_or |= k;
  if ((all_or >> 40) == 0 && n <= (size_t(1) << 24)) {
    std::vector<uint64_t> a(n), tmp;
    for (size_t i = 0; i < n; ++i) a[i] = (keys[i] << 24) | values[i];
    radix_sort(a, tmp, 24, 64, [](uint64_t x) { return x; });
    for (size_t i = 0; i < n; ++i) keys[i] = a[i] >> 24, values[i] = uint32_t(a[i] & 0xFFFFFF);
    return;
  }
  std::vector<std::pair<uint64_t, uint32_t>> a(n), tmp;
  for (size_t i = 0; i < n; ++i) a[i] = {keys[i], values[i]};
  radix_sort(a, tmp, 0, 64, [](const std::pair<uint64_t, uint32_t>& x) { return x.first; });
  for (size_t i = 0; i < n; ++i) keys[i] = a[i].first, values[i] = a[i].second;
}

#if !defined(__SSE2__)
// Spreads the low 16 bits of x so that bit i lands at bit 4i (10 used: 40-bit codes).
uint64_t spread4(uint64_t x) {
  x &= 0xFFFF;
  x = (x | (x << 24)) & 0x000000FF000000FFull;
  x = (x | (x << 12)) & 0x000F000F000F000Full;
  x = (x | (x << 6)) & 0x0303030303030303ull;
  x = (x | (x << 3)) & 0x1111111111111111ull;
  return x;
}
#endif

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// [SECTION] BVH build

// Node n's box from its bounds l, h: centre and half extent, and the float copy f. The
// SSE2 path computes the same values, two lanes per op.
#if defined(__SSE2__)
__attribute__((always_inline)) inline void store_box2(BvhNode& n, float* f, __m128d l01, __m128d l23, __m128d h01, __m128d h23) {
  const __m128d half = _mm_set1_pd(0.5), grow = _mm_set1_pd(1 + 1e-12), slack = _mm_set1_pd(1e-12);
  const __m128d sign = _mm_set1_pd(-0.0), grow_f = _mm_set1_pd(1 + 1e-6), tiny = _mm_set1_pd(1e-30);
  const __m128d c01 = _mm_mul_pd(half, _mm_add_pd(l01, h01)), c23 = _mm_mul_pd(half, _mm_add_pd(l23, h23));
  // A hair of slack so rounding in the rotation never makes the bound optimistic.
  const __m128d s01 = _mm_mul_pd(slack, _mm_add_pd(_mm_andnot_pd(sign, l01), _mm_andnot_pd(sign, h01)));
  const __m128d s23 = _mm_mul_pd(slack, _mm_add_pd(_mm_andnot_pd(sign, l23), _mm_andnot_pd(sign, h23)));
  const __m128d e01 = _mm_add_pd(_mm_mul_pd(_mm_mul_pd(half, _mm_sub_pd(h01, l01)), grow), s01);
  const __m128d e23 = _mm_add_pd(_mm_mul_pd(_mm_mul_pd(half, _mm_sub_pd(h23, l23)), grow), s23);
  _mm_storeu_pd(n.centre, c01), _mm_storeu_pd(n.centre + 2, c23);
  _mm_storeu_pd(n.half, e01), _mm_storeu_pd(n.half + 2, e23);
  // The float copy, conservative: the float centre's rounding error goes into the half
  // extent, which rounds up (float(x) >= x (1 - 2^-24): the 1e-6, and 1e-30 for tiny
  // extents, make it >= the double one).
  const __m128 cf = _mm_movelh_ps(_mm_cvtpd_ps(c01), _mm_cvtpd_ps(c23));
  const __m128d d01 = _mm_add_pd(e01, _mm_andnot_pd(sign, _mm_sub_pd(c01, _mm_cvtps_pd(cf))));
  const __m128d d23 = _mm_add_pd(e23, _mm_andnot_pd(sign, _mm_sub_pd(c23, _mm_cvtps_pd(_mm_movehl_ps(cf, cf)))));
  const __m128 hf = _mm_movelh_ps(_mm_cvtpd_ps(_mm_add_pd(_mm_mul_pd(d01, grow_f), tiny)),
                                  _mm_cvtpd_ps(_mm_add_pd(_mm_mul_pd(d23, grow_f), tiny)));
  _mm_storeu_ps(f, cf), _mm_storeu_ps(f + 4, hf);
}
#endif

inline void store_box(BvhNode& n, float* f, const double* l, const double* h) {
#if defined(__SSE2__)
  store_box2(n, f, _mm_loadu_pd(l), _mm_loadu_pd(l + 2), _mm_loadu_pd(h), _mm_loadu_pd(h + 2));
#else
  for (int k = 0; k < 4; ++k) {
    n.centre[k] = 0.5 * (l[k] + h[k]);
    n.half[k] = 0.5 * (h[k] - l[k]) * (1 + 1e-12) + 1e-12 * (std::abs(l[k]) + std::abs(h[k]));
  }
  for (int k = 0; k < 4; ++k) {
    const float c = float(n.centre[k]);
    const double hd = n.half[k] + std::abs(n.centre[k] - double(c));
    f[k] = c, f[4 + k] = float(hd * (1 + 1e-6) + 1e-30);
  }
#endif
}

// A large mesh's triangles, reached in leaf order, and their vertices miss every cache:
// asked for some entries ahead, in two steps (the triangle, then its vertices), they have
// arrived when boxed (a refit of 1M triangles ~40% faster). Not for meshes that sit in
// the caches (100k triangles: ~8% slower).
constexpr size_t kPrefetchFrom = size_t(1) << 18;  // triangles
constexpr size_t kPrefetchAhead = 32;                // entries of order
struct TrianglePrefetch {
  const glm::u32vec3* tri;
  const double* pos;  // 4 per vertex
  size_t nv;
  const uint32_t* order;
  void triangle(size_t k) const { __builtin_prefetch(tri + order[k]); }
  void vertices(size_t k) const {
    const glm::u32vec3 t = tri[order[k]];
    if (t.x >= nv || t.y >= nv || t.z >= nv) return;
    for (uint32_t v : {t.x, t.y, t.z}) __builtin_prefetch(pos + 4 * size_t(v)), __builtin_prefetch(pos + 4 * size_t(v) + 3);
  }
};

constexpr uint32_t kLeafSize = 4;  // 8 builds 5% faster but ticks 20% slower

// A tree's leaf vertices, their ids going back to the recycled memory with the last copy
// of the tree.
std::shared_ptr<LeafVertices> new_leaf_vertices(size_t primitives) {
  LeafVertices* v = new LeafVertices;
  v->ids = recycled().take<uint32_t>(3 * primitives);
  v->ids.resize(3 * primitives);
  return std::shared_ptr<LeafVertices>(v, [](LeafVertices* p) {
    recycled().give(std::move(p->ids));
    delete p;
  });
}

// The distinct vertices of triangles tri[order[b, e)] (e - b <= kLeafSize) into
// out[0, 3 (e - b)) in the order they first appear, kNoVertex after the last; ids past
// nv are left out (*bad set: the leaf's box then holds the origin, as such a triangle's
// box is the origin's) and raise *top like the others. Branch-free: which of 12 ids
// repeat an earlier one is data (a 100k build was 15-20% slower with a search that
// branched on it).
static_assert(kLeafSize <= 4);
inline void gather_leaf_vertices(const glm::u32vec3* tri, const uint32_t* order, uint32_t b, uint32_t e, size_t nv,
                                 uint32_t* out, uint32_t* top, bool* bad) {
  alignas(16) uint32_t a[12];
  uint32_t high = *top, past = 0;
  const uint32_t m = 3 * (e - b);
  for (uint32_t i = b; i < e; ++i) {
    const glm::u32vec3 t = tri[order[i]];
    for (int c = 0; c < 3; ++c) {
      const uint32_t v = t[c];
      high = std::max(high, v);
      past |= v >= nv;
      a[3 * (i - b) + uint32_t(c)] = v < nv ? v : kNoVertex;
    }
  }
  for (uint32_t k = m; k < 12; ++k) a[k] = kNoVertex;
  uint32_t n = 0;
#if defined(__SSE2__)
  const __m128i a0 = _mm_load_si128(reinterpret_cast<const __m128i*>(a)),
                a1 = _mm_load_si128(reinterpret_cast<const __m128i*>(a + 4)),
                a2 = _mm_load_si128(reinterpret_cast<const __m128i*>(a + 8));
  for (uint32_t j = 0; j < m; ++j) {
    const __m128i x = _mm_set1_epi32(int(a[j]));
    const uint32_t same = uint32_t(_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(a0, x)))) |
                          uint32_t(_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(a1, x)))) << 4 |
                          uint32_t(_mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(a2, x)))) << 8;
    out[n] = a[j];
    n += (same & ((1u << j) - 1)) == 0 && a[j] != kNoVertex;
  }
#else
  for (uint32_t j = 0; j < m; ++j) {
    bool earlier = false;
    for (uint32_t k = 0; k < j; ++k) earlier |= a[k] == a[j];
    out[n] = a[j];
    n += !earlier && a[j] != kNoVertex;
  }
#endif
  for (uint32_t k = n; k < m; ++k) out[k] = kNoVertex;
  *top = high;
  if (past) *bad = true;
}

// The box of a leaf's vertices ids[0, n) (up to the first kNoVertex; each < the surface's
// vertex count): min and max take (vertex, box so far), so that a build and every refit
// box the same positions to the same bits. SSE2: two lanes per op, the same values.
#if defined(__SSE2__)
__attribute__((always_inline)) inline void box_vertices(const double* pos, const uint32_t* ids, uint32_t n,
                                                        __m128d& l01, __m128d& l23, __m128d& h01, __m128d& h23) {
  l01 = l23 = _mm_set1_pd(std::numeric_limits<double>::infinity());
  h01 = h23 = _mm_set1_pd(-std::numeric_limits<double>::infinity());
  for (uint32_t k = 0; k < n && ids[k] != kNoVertex; ++k) {
    const double* a = pos + 4 * size_t(ids[k]);
    const __m128d a01 = _mm_loadu_pd(a), a23 = _mm_loadu_pd(a + 2);
    l01 = _mm_min_pd(a01, l01), l23 = _mm_min_pd(a23, l23);
    h01 = _mm_max_pd(a01, h01), h23 = _mm_max_pd(a23, h23);
  }
}
#endif
inline void box_vertices(const double* pos, const uint32_t* ids, uint32_t n, glm::dvec4* lo, glm::dvec4* hi) {
#if defined(__SSE2__)
  __m128d l01, l23, h01, h23;
  box_vertices(pos, ids, n, l01, l23, h01, h23);
  _mm_storeu_pd(&lo->x, l01), _mm_storeu_pd(&lo->z, l23), _mm_storeu_pd(&hi->x, h01), _mm_storeu_pd(&hi->z, h23);
#else
  glm::dvec4 l(std::numeric_limits<double>::infinity()), h(-std::numeric_limits<double>::infinity());
  for (uint32_t k = 0; k < n && ids[k] != kNoVertex; ++k) {
    const glm::dvec4 a(pos[4 * size_t(ids[k])], pos[4 * size_t(ids[k]) + 1], pos[4 * size_t(ids[k]) + 2],
                       pos[4 * size_t(ids[k]) + 3]);
    for (int c = 0; c < 4; ++c) l[c] = a[c] < l[c] ? a[c] : l[c], h[c] = a[c] > h[c] ? a[c] : h[c];
  }
  *lo = l, *hi = h;
#endif
}

template <class BoxFn>
struct Builder {
  BoxFn& box;  // box(i, &lo, &hi): primitive i's 4D bounds
  const std::vector<uint64_t>& codes;  // sorted; the Morton code of order[i] is codes[i] >> code_shift
  const std::vector<uint32_t>& order;  // primitives in code order (leaves index into it)
  BvhNode* nodes;                      // the tree's, sized by count()
  float* boxf;
  int code_shift = 0;
  const TrianglePrefetch* prefetch = nullptr;  // for a large mesh's leaves
  const Surface* surface = nullptr;            // a surface's tree: its leaves by their vertices
  uint32_t* leaf_ids = nullptr;                // LeafVertices::ids, for a surface
  uint32_t top = 0;                            // the largest vertex id seen
  uint32_t next = 0;                           // the next free node
  uint32_t depth = 0;                          // the deepest leaf built

  // How many nodes build(., b, e, ...) makes: the arrays are sized once, exactly (a copy
  // of an index of the same mesh can lend its memory), and a subtree can be built in its
  // final place.
  uint32_t count(uint32_t b, uint32_t e) const {
    if (e - b <= kLeafSize) return 1;
    const uint32_t split = split_of(b, e);
    return 1 + count(b, split) + count(split, e);
  }

  // Builds the node for order[b, e) at nodes[at], its subtree at next on; returns its box
  // through blo/bhi.
  void build(uint32_t at, uint32_t b, uint32_t e, uint32_t level, glm::dvec4* blo, glm::dvec4* bhi) {
    depth = std::max(depth, level);
    if (e - b <= kLeafSize && surface) {
      // Boxed from its vertices, as a refit boxes it.
      if (prefetch)
        for (uint32_t i = b; i < e; ++i) {
          if (i + 2 * kPrefetchAhead < order.size()) prefetch->triangle(i + 2 * kPrefetchAhead);
          if (i + kPrefetchAhead < order.size()) prefetch->vertices(i + kPrefetchAhead);
        }
      uint32_t* ids = leaf_ids + 3 * size_t(b);
      bool bad = false;
      gather_leaf_vertices(surface->triangles.data(), order.data(), b, e, surface->positions.size(), ids, &top, &bad);
      glm::dvec4 l, h;
      box_vertices(&surface->positions.data()->x, ids, 3 * (e - b), &l, &h);
      if (bad) l = glm::min(l, glm::dvec4(0)), h = glm::max(h, glm::dvec4(0));
      set(at, l, h, b, e - b);
      *blo = l, *bhi = h;
      return;
    }
    if (e - b <= kLeafSize) {
      glm::dvec4 l(std::numeric_limits<double>::infinity()), h(-std::numeric_limits<double>::infinity());
      for (uint32_t i = b; i < e; ++i) {
        glm::dvec4 pl, ph;
        box(order[i], &pl, &ph);
        l = glm::min(l, pl);
        h = glm::max(h, ph);
      }
      set(at, l, h, b, e - b);
      *blo = l, *bhi = h;
      return;
    }
    const uint32_t split = split_of(b, e);
    const uint32_t left = next++;
    glm::dvec4 ll, lh, rl, rh;
    build(left, b, split, level + 1, &ll, &lh);
    const uint32_t right = next++;
    build(right, split, e, level + 1, &rl, &rh);
    const glm::dvec4 l = glm::min(ll, rl), h = glm::max(lh, rh);
    set(at, l, h, right, 0);
    *blo = l, *bhi = h;
  }

  // Where order[b, e) splits: at the highest bit in which its first and last codes differ
  // (the middle when all codes are equal).
  uint32_t split_of(uint32_t b, uint32_t e) const {
    uint32_t split = b + (e - b) / 2;
    const uint64_t first = codes[b] >> code_shift, last = codes[e - 1] >> code_shift;
    if (first != last) {
      const int bit = 63 - __builtin_clzll(first ^ last) + code_shift;
      // First index whose code has that bit set (codes are sorted and share the prefix).
      uint32_t l = b, h = e - 1;
      while (l < h) {
        uint32_t m = l + (h - l) / 2;
        if ((codes[m] >> bit) & 1) h = m;
        else l = m + 1;
      }
      if (l > b && l < e) split = l;
    }
    return split;
  }

  void set(uint32_t at, const glm::dvec4& l, const glm::dvec4& h, uint32_t first, uint32_t count) {
    BvhNode& n = nodes[at];
    n.first = first;
    n.count = count;
    store_box(n, boxf + 8 * size_t(at), &l.x, &h.x);
  }
};

}  // namespace

namespace {

// Runs fn(begin, end) over two halves of [0, n) at once (the second on a new thread) when
// n is large, else over all of it here.
template <class Fn>
void two_halves(size_t n, Fn&& fn) {
  if (n < 100000) {
    fn(size_t(0), n);
    return;
  }
  std::thread second([&] { fn(n / 2, n); });
  fn(size_t(0), n / 2);
  second.join();
}

// surface: the surface whose triangles the primitives are, or null: its tree's leaves are
// listed and boxed by their vertices (LeafVertices), a large one's read ahead.
template <class BoxFn>
Bvh4 build_bvh4_with(size_t n, BoxFn box, const Surface* surface = nullptr) {
  Bvh4 out;
  if (n == 0) return out;
  // Two passes over the boxes (bounds of the centroids, then codes), each on two threads
  // for a large mesh: recomputing a box is cheaper than writing and reading back an array.
  std::array<std::array<glm::dvec4, 2>, 2> half_bounds;
  for (auto& hb : half_bounds) hb = {glm::dvec4(HUGE_VAL), glm::dvec4(-HUGE_VAL)};
  two_halves(n, [&](size_t b, size_t e) {
    glm::dvec4 lo(HUGE_VAL), hi(-HUGE_VAL);
    for (size_t i = b; i < e; ++i) {
      glm::dvec4 l, h;
      box(uint32_t(i), &l, &h);
      const glm::dvec4 c = 0.5 * (l + h);
      lo = glm::min(lo, c);
      hi = glm::max(hi, c);
    }
    half_bounds[b == 0 ? 0 : 1] = {lo, hi};
  });
  const glm::dvec4 blo = glm::min(half_bounds[0][0], half_bounds[1][0]);
  const glm::dvec4 bhi = glm::max(half_bounds[0][1], half_bounds[1][1]);
  std::vector<uint64_t> codes;  // sorted, code << code_shift (and the primitive below it)
  int code_shift = 0;
  out.order = recycled().take<uint32_t>(n);
  out.order.resize(n);
  glm::dvec4 scale;
  // One scale for all four axes: the Morton cells are cubes, so the splits at code bits
  // follow the shape (per-axis scales would cut a long, thin object across too early).
  double span = 0;
  for (int k = 0; k < 4; ++k) span = std::max(span, bhi[k] - blo[k]);
  for (int k = 0; k < 4; ++k) scale[k] = span > 0 ? 1023.0 / span : 0.0;
#if defined(__SSE2__)
  // The same codes, two axes per op: clamp as min(max(t, 0), 1023) (a NaN goes to 0, as
  // the scalar conversion's 2^63 masked by spread4 did), spread4 in 64-bit lanes.
  const __m128d blo01 = _mm_loadu_pd(&blo.x), blo23 = _mm_loadu_pd(&blo.z);
  const __m128d scale01 = _mm_loadu_pd(&scale.x), scale23 = _mm_loadu_pd(&scale.z);
  auto code_of = [&](size_t i) {
    glm::dvec4 l, h;
    box(uint32_t(i), &l, &h);
    const __m128d half = _mm_set1_pd(0.5), zero = _mm_setzero_pd(), top = _mm_set1_pd(1023.0);
    const __m128d c01 = _mm_mul_pd(half, _mm_add_pd(_mm_loadu_pd(&l.x), _mm_loadu_pd(&h.x)));
    const __m128d c23 = _mm_mul_pd(half, _mm_add_pd(_mm_loadu_pd(&l.z), _mm_loadu_pd(&h.z)));
    const __m128d q01 = _mm_min_pd(_mm_max_pd(_mm_mul_pd(_mm_sub_pd(c01, blo01), scale01), zero), top);
    const __m128d q23 = _mm_min_pd(_mm_max_pd(_mm_mul_pd(_mm_sub_pd(c23, blo23), scale23), zero), top);
    const __m128i q = _mm_unpacklo_epi64(_mm_cvttpd_epi32(q01), _mm_cvttpd_epi32(q23));  // 4 x int32
    auto spread = [](__m128i x) {
      x = _mm_and_si128(_mm_or_si128(x, _mm_slli_epi64(x, 24)), _mm_set1_epi64x(0x000000FF000000FFll));
      x = _mm_and_si128(_mm_or_si128(x, _mm_slli_epi64(x, 12)), _mm_set1_epi64x(0x000F000F000F000Fll));
      x = _mm_and_si128(_mm_or_si128(x, _mm_slli_epi64(x, 6)), _mm_set1_epi64x(0x0303030303030303ll));
      return _mm_and_si128(_mm_or_si128(x, _mm_slli_epi64(x, 3)), _mm_set1_epi64x(0x1111111111111111ll));
    };
    const __m128i s01 = spread(_mm_unpacklo_epi32(q, _mm_setzero_si128()));  // axes 0, 1
    const __m128i s23 = spread(_mm_unpackhi_epi32(q, _mm_setzero_si128()));  // axes 2, 3
    // Axis k at shift 3 - k: (s0 << 2 | s2) << 1 | (s1 << 2 | s3).
    const __m128i t = _mm_or_si128(_mm_slli_epi64(s01, 2), s23);
    return uint64_t(_mm_cvtsi128_si64(t)) << 1 | uint64_t(_mm_cvtsi128_si64(_mm_unpackhi_epi64(t, t)));
  };
#else
  auto code_of = [&](size_t i) {
    glm::dvec4 l, h;
    box(uint32_t(i), &l, &h);
    const glm::dvec4 c = 0.5 * (l + h);
    uint64_t code = 0;
    for (int k = 0; k < 4; ++k) {
      const double q = std::clamp((c[k] - blo[k]) * scale[k], 0.0, 1023.0);
      code |= spread4(uint64_t(q)) << (3 - k);
    }
    return code;
  };
#endif
  if (n < 4096) {
    // Small: the packed words (code << 24 | primitive, all distinct) by std::sort, the same
    // order the radix sort gives, without its 64 KB of histograms.
    std::vector<uint64_t> a(n);
    for (size_t i = 0; i < n; ++i) a[i] = code_of(i) << 24 | i;
    std::sort(a.begin(), a.end());
    for (size_t i = 0; i < n; ++i) out.order[i] = uint32_t(a[i] & 0xFFFFFF);
    codes.swap(a), code_shift = 24;
  } else if (n <= (size_t(1) << 24)) {
    // Every mesh the app makes: (code << 24 | primitive) packed in one word, the digit
    // histograms counted as the codes are made, then four 11-bit passes of 8 bytes each
    // (the last also writing order); the words stay as the sorted codes.
    constexpr int kDigits = 4;  // the 40-bit code in bits 24..63
    std::vector<uint64_t> a = recycled().take<uint64_t>(n), b = recycled().take<uint64_t>(n);
    a.resize(n), b.resize(n);
    std::array<std::array<std::array<uint32_t, 2048>, kDigits>, 2> hist{};
    two_halves(n, [&](size_t lo, size_t hi) {
      auto& hg = hist[lo == 0 ? 0 : 1];
      for (size_t i = lo; i < hi; ++i) {
        const uint64_t x = code_of(i) << 24 | i;
        a[i] = x;
        for (int d = 0; d < kDigits; ++d) ++hg[d][(x >> (24 + 11 * d)) & 0x7FF];
      }
    });
    // A digit equal in every code needs no pass.
    std::array<bool, kDigits> varies{};
    int last = -1;
    for (int d = 0; d < kDigits; ++d) {
      uint32_t nonzero = 0;
      for (size_t v = 0; v < 2048; ++v) nonzero += hist[0][d][v] + hist[1][d][v] > 0;
      if ((varies[d] = nonzero > 1)) last = d;
    }
    for (int d = 0; d < kDigits; ++d) {
      if (!varies[d]) continue;
      uint32_t sum = 0;
      std::array<uint32_t, 2048> start;
      for (size_t v = 0; v < 2048; ++v) start[v] = sum, sum += hist[0][d][v] + hist[1][d][v];
      const int shift = 24 + 11 * d;
      if (d == last) {
        for (uint64_t x : a) {
          const uint32_t at = start[(x >> shift) & 0x7FF]++;
          b[at] = x, out.order[at] = uint32_t(x & 0xFFFFFF);
        }
      } else {
        for (uint64_t x : a) b[start[(x >> shift) & 0x7FF]++] = x;
      }
      a.swap(b);
    }
    if (last < 0)
      for (size_t i = 0; i < n; ++i) out.order[i] = uint32_t(a[i] & 0xFFFFFF);
    codes.swap(a), code_shift = 24;
    recycled().give(std::move(b));
  } else {
    codes = recycled().take<uint64_t>(n);
    codes.resize(n);
    two_halves(n, [&](size_t lo, size_t hi) {
      for (size_t i = lo; i < hi; ++i) codes[i] = code_of(i), out.order[i] = uint32_t(i);
    });
    sort_by_key(codes, out.order);
  }
  TrianglePrefetch prefetch{};
  if (surface && n >= kPrefetchFrom)
    prefetch = {surface->triangles.data(), &surface->positions.data()->x, surface->positions.size(),
                out.order.data()};
  Builder<BoxFn> b{box, codes, out.order, nullptr, nullptr, code_shift, prefetch.tri ? &prefetch : nullptr};
  std::shared_ptr<LeafVertices> leaf_vertices;
  if (surface) {
    leaf_vertices = new_leaf_vertices(n);
    b.surface = surface, b.leaf_ids = leaf_vertices->ids.data();
  }
  const bool two = n >= 100000 && n > kLeafSize;
  // A large tree: the root's two subtrees are counted and then built at once, in place
  // (preorder: left child = this + 1, right = first).
  const uint32_t split = two ? b.split_of(0, uint32_t(n)) : 0;
  uint32_t left_count = 0, right_count = 0, total = 0;
  if (two) {
    std::thread right_counter([&] { right_count = b.count(split, uint32_t(n)); });
    left_count = b.count(0, split);
    right_counter.join();
    total = 1 + left_count + right_count;
  } else {
    total = b.count(0, uint32_t(n));
  }
  out.nodes = recycled().take<BvhNode>(total);
  out.nodes.resize(total);
  out.boxf = recycled().take_floats(8 * size_t(total));
  b.nodes = out.nodes.data(), b.boxf = out.boxf.get();
  glm::dvec4 l, h;
  if (!two) {
    b.next = 1;
    b.build(0, 0, uint32_t(n), 1, &l, &h);
    out.depth = b.depth;
    if (leaf_vertices) leaf_vertices->top = b.top, out.leaf_vertices = std::move(leaf_vertices);
    recycled().give(std::move(codes));
    return out;
  }
  Builder<BoxFn> rb = b;
  rb.next = 2 + left_count;
  glm::dvec4 rl, rh;
  std::thread right_builder([&] { rb.build(1 + left_count, split, uint32_t(n), 2, &rl, &rh); });
  b.next = 2;
  glm::dvec4 ll, lh;
  b.build(1, 0, split, 2, &ll, &lh);
  right_builder.join();
  out.depth = std::max(b.depth, rb.depth);
  if (leaf_vertices) leaf_vertices->top = std::max(b.top, rb.top), out.leaf_vertices = std::move(leaf_vertices);
  b.set(0, glm::min(ll, rl), glm::max(lh, rh), 1 + left_count, 0);
  recycled().give(std::move(codes));
  return out;
}

}  // namespace

Bvh4 build_bvh4(const std::vector<glm::dvec4>& lo, const std::vector<glm::dvec4>& hi) {
  return build_bvh4_with(std::min(lo.size(), hi.size()), [&](uint32_t i, glm::dvec4* l, glm::dvec4* h) {
    *l = lo[i];
    *h = hi[i];
  });
}

// [SECTION] Adjacency

std::vector<glm::u32vec3> triangle_adjacency(const Surface& s) {
  // Vertex -> incident triangles (CSR by counting), then each edge (a, b) looks for the
  // other triangles around a that contain b: O(F x valence), no sort.
  const size_t f = s.triangles.size(), nv = s.positions.size();
  std::vector<glm::u32vec3> nb = recycled().take<glm::u32vec3>(f);
  nb.assign(f, glm::u32vec3(kNoNeighbor));
  std::vector<uint32_t> start = recycled().take<uint32_t>(nv + 1);
  start.assign(nv + 1, 0);
  for (const glm::u32vec3& t : s.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < nv) ++start[t[k] + 1];
  for (size_t i = 0; i < nv; ++i) start[i + 1] += start[i];
  std::vector<uint32_t> fill = recycled().take<uint32_t>(nv);
  std::vector<uint32_t> around = recycled().take<uint32_t>(start[nv]);
  fill.assign(start.begin(), start.end() - 1);
  around.resize(start[nv]);
  for (size_t t = 0; t < f; ++t)
    for (int k = 0; k < 3; ++k)
      if (s.triangles[t][k] < nv) around[fill[s.triangles[t][k]]++] = uint32_t(t);
  for (size_t t = 0; t < f; ++t) {
    const glm::u32vec3& tri = s.triangles[t];
    for (int e = 0; e < 3; ++e) {
      if (nb[t][e] != kNoNeighbor) continue;
      const uint32_t a = tri[e], b = tri[(e + 1) % 3];
      if (a >= nv || b >= nv || a == b) continue;
      // The first other triangle around a with edge (a, b) whose slot is free: the first
      // two of a non-manifold fan pair up, the rest stay boundary.
      for (uint32_t i = start[a]; i < start[a + 1]; ++i) {
        const uint32_t g = around[i];
        const glm::u32vec3& o = s.triangles[g];
        if ((o.x != b && o.y != b && o.z != b) || g == t) continue;  // most triangles around a
        int slot = -1;
        for (int k = 0; k < 3; ++k) {
          const uint32_t x = o[k], y = o[(k + 1) % 3];
          if ((x == a && y == b) || (x == b && y == a)) slot = k;
        }
        if (slot < 0 || nb[g][slot] != kNoNeighbor) continue;
        nb[t][e] = g;
        nb[g][slot] = uint32_t(t);
        break;
      }
    }
  }
  recycled().give(std::move(start));
  recycled().give(std::move(fill));
  recycled().give(std::move(around));
  return nb;
}

SurfaceIndex build_surface_index(const Surface& s) {
  SurfaceIndex idx;
  const auto t_start = std::chrono::steady_clock::now();
  const size_t f = s.triangles.size();
  // Large meshes: the adjacency builds on a second thread while the BVH builds here.
  std::thread adjacency;
  if (f >= 200000) {
    adjacency = std::thread([&idx, &s] {
      const auto t0 = std::chrono::steady_clock::now();
      idx.neighbors = triangle_adjacency(s);
      idx.build_ms_adjacency = ms_since(t0);
    });
  }
  const size_t nv = s.positions.size();
  auto box = [&s, nv](uint32_t t, glm::dvec4* lo, glm::dvec4* hi) {
    const glm::u32vec3& tri = s.triangles[t];
    if (tri.x >= nv || tri.y >= nv || tri.z >= nv) {  // never read out of range (build_geometry validates)
      *lo = *hi = glm::dvec4(0);
      return;
    }
    const glm::dvec4 &a = s.positions[tri.x], &b = s.positions[tri.y], &c = s.positions[tri.z];
#if defined(__SSE2__)
    // glm::min(x, y) is (y < x ? y : x), _mm_min_pd(y, x): the same bits, two lanes an op.
    const __m128d a01 = _mm_loadu_pd(&a.x), a23 = _mm_loadu_pd(&a.z), b01 = _mm_loadu_pd(&b.x),
                  b23 = _mm_loadu_pd(&b.z), c01 = _mm_loadu_pd(&c.x), c23 = _mm_loadu_pd(&c.z);
    _mm_storeu_pd(&lo->x, _mm_min_pd(_mm_min_pd(c01, b01), a01));
    _mm_storeu_pd(&lo->z, _mm_min_pd(_mm_min_pd(c23, b23), a23));
    _mm_storeu_pd(&hi->x, _mm_max_pd(_mm_max_pd(c01, b01), a01));
    _mm_storeu_pd(&hi->z, _mm_max_pd(_mm_max_pd(c23, b23), a23));
#else
    *lo = glm::min(a, glm::min(b, c));
    *hi = glm::max(a, glm::max(b, c));
#endif
  };
  idx.bvh = build_bvh4_with(f, box, &s);
  idx.build_ms_bvh = ms_since(t_start);
  if (adjacency.joinable()) {
    adjacency.join();
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    idx.neighbors = triangle_adjacency(s);
    idx.build_ms_adjacency = ms_since(t0);
  }
  idx.build_ms_total = ms_since(t_start);
  return idx;
}

// [SECTION] Refit: new positions, the same topology

namespace {
// One node's box again: a leaf from its primitives' boxes, an internal node from its two
// children's stored boxes (slack included). The full and the partial refit both box every
// node this way, so a partial refit gives the same boxes, bit for bit, as a full one.
template <class BoxFn>
inline void rebox_node(Bvh4& bvh, BoxFn& box, uint32_t i) {
  BvhNode& node = bvh.nodes[i];
  glm::dvec4 l, h;
  if (node.count) {
    l = glm::dvec4(std::numeric_limits<double>::infinity()), h = -l;
    for (uint32_t k = node.first; k < node.first + node.count; ++k) {
      glm::dvec4 pl, ph;
      box(bvh.order[k], &pl, &ph);
      l = glm::min(l, pl), h = glm::max(h, ph);
    }
  } else {
    const BvhNode &a = bvh.nodes[i + 1], &c = bvh.nodes[node.first];
    for (int k = 0; k < 4; ++k) {
      l[k] = std::min(a.centre[k] - a.half[k], c.centre[k] - c.half[k]);
      h[k] = std::max(a.centre[k] + a.half[k], c.centre[k] + c.half[k]);
    }
  }
  store_box(node, bvh.boxf.get() + 8 * size_t(i), &l.x, &h.x);
}

// Every node's box again, keeping the tree: children follow their parent in preorder, so
// one flat pass from the last node back meets children first. Allocates nothing.
template <class BoxFn>
void refit_bvh4_with(Bvh4& bvh, BoxFn box) {
  for (size_t i = bvh.nodes.size(); i-- > 0;) rebox_node(bvh, box, uint32_t(i));
}

// A surface tree's nodes boxed again, children before parents: a leaf from its vertices
// (LeafVertices, each checked < the vertex count before), an internal node from its
// children's stored boxes as rebox_node does, two lanes per op (min/max take their
// operands in std::min's order, so even ties of -0 and 0 come out as the scalar form's).
// The full and the partial refit both run this, so they agree bit for bit. Inlined into
// the caller's loop. Boxing a leaf from its triangles read each triangle through order
// (a jump in leaf order) and 12 vertices for about 6 distinct ones, and the range check
// was a pass of its own over every index (SSE2 has no unsigned max): without them a 100k
// refit takes about 30% less.
struct SurfaceRebox {
  BvhNode* nodes;
  float* boxf;
  const uint32_t* ids;  // LeafVertices::ids
  const double* pos;    // 4 per vertex

  template <bool kPrefetch>
  __attribute__((always_inline)) inline void operator()(uint32_t i) const {
    BvhNode& node = nodes[i];
#if defined(__SSE2__)
    __m128d l01, l23, h01, h23;
    if (node.count) {
      const uint32_t* v = ids + 3 * size_t(node.first);
      if (kPrefetch) {
        // A large mesh's vertices, reached in leaf order, miss every cache: ask for those
        // of the leaves a few ahead (the full refit goes down the slots).
        const size_t ahead = 3 * kPrefetchAhead;
        if (3 * size_t(node.first) >= ahead)
          for (uint32_t k = 0; k < 3 * node.count; ++k)
            if (v[k - ahead] != kNoVertex)
              __builtin_prefetch(pos + 4 * size_t(v[k - ahead])), __builtin_prefetch(pos + 4 * size_t(v[k - ahead]) + 3);
      }
      box_vertices(pos, v, 3 * node.count, l01, l23, h01, h23);
    } else {
      // std::min(x, y) is (y < x ? y : x), _mm_min_pd(y, x); max likewise.
      const BvhNode &a = nodes[i + 1], &c = nodes[node.first];
      const __m128d ac01 = _mm_loadu_pd(a.centre), ac23 = _mm_loadu_pd(a.centre + 2);
      const __m128d ah01 = _mm_loadu_pd(a.half), ah23 = _mm_loadu_pd(a.half + 2);
      const __m128d cc01 = _mm_loadu_pd(c.centre), cc23 = _mm_loadu_pd(c.centre + 2);
      const __m128d ch01 = _mm_loadu_pd(c.half), ch23 = _mm_loadu_pd(c.half + 2);
      l01 = _mm_min_pd(_mm_sub_pd(cc01, ch01), _mm_sub_pd(ac01, ah01));
      l23 = _mm_min_pd(_mm_sub_pd(cc23, ch23), _mm_sub_pd(ac23, ah23));
      h01 = _mm_max_pd(_mm_add_pd(cc01, ch01), _mm_add_pd(ac01, ah01));
      h23 = _mm_max_pd(_mm_add_pd(cc23, ch23), _mm_add_pd(ac23, ah23));
    }
    store_box2(node, boxf + 8 * size_t(i), l01, l23, h01, h23);
#else
    glm::dvec4 l, h;
    if (node.count) {
      box_vertices(pos, ids + 3 * size_t(node.first), 3 * node.count, &l, &h);
    } else {
      const BvhNode &a = nodes[i + 1], &c = nodes[node.first];
      for (int k = 0; k < 4; ++k) {
        l[k] = std::min(a.centre[k] - a.half[k], c.centre[k] - c.half[k]);
        h[k] = std::max(a.centre[k] + a.half[k], c.centre[k] + c.half[k]);
      }
    }
    store_box(node, boxf + 8 * size_t(i), &l.x, &h.x);
#endif
  }
};

// s's leaf vertices for idx's tree (the build makes them; a tree that lacks them gets
// them here, once), or null when its vertices are out of s's range: the refits' check.
const LeafVertices* leaf_vertices_for(Bvh4& bvh, const Surface& s) {
  if (!bvh.leaf_vertices || bvh.leaf_vertices->ids.size() != 3 * bvh.order.size()) {
    for (uint32_t o : bvh.order)  // an order entry past the triangles never comes from a build
      if (o >= s.triangles.size()) return nullptr;
    auto v = new_leaf_vertices(bvh.order.size());
    uint32_t top = 0;
    bool bad = false;
    for (const BvhNode& n : bvh.nodes)
      if (n.count && n.first + size_t(n.count) <= bvh.order.size())
        gather_leaf_vertices(s.triangles.data(), bvh.order.data(), n.first, n.first + n.count, s.positions.size(),
                             v->ids.data() + 3 * size_t(n.first), &top, &bad);
    v->top = top;
    bvh.leaf_vertices = std::move(v);
  }
  if (!s.triangles.empty() && size_t(bvh.leaf_vertices->top) >= s.positions.size()) return nullptr;
  return bvh.leaf_vertices.get();
}
}  // namespace

bool refit_surface_index(SurfaceIndex& idx, const Surface& s) {
  if (idx.bvh.order.size() != s.triangles.size() || idx.neighbors.size() != s.triangles.size()) return false;
  if (s.triangles.empty()) return true;
  const LeafVertices* lv = leaf_vertices_for(idx.bvh, s);
  if (!lv) return false;
  static_assert(sizeof(glm::dvec4) == 4 * sizeof(double));
  const SurfaceRebox r{idx.bvh.nodes.data(), idx.bvh.boxf.get(), lv->ids.data(), &s.positions.data()->x};
  // One pass from the last node back: in preorder children follow their parent.
  if (s.triangles.size() >= kPrefetchFrom)
    for (size_t i = idx.bvh.nodes.size(); i-- > 0;) r.operator()<true>(uint32_t(i));
  else
    for (size_t i = idx.bvh.nodes.size(); i-- > 0;) r.operator()<false>(uint32_t(i));
  return true;
}

bool refit_curve_index(CurveIndex& idx, const Curve& c) {
  const size_t n = c.positions.size();
  const size_t segs = n < 2 ? 0 : (c.closed ? n : n - 1);
  if (segs != idx.segment_count || idx.bvh.order.size() != segs) return false;
  refit_bvh4_with(idx.bvh, [&c, n](uint32_t i, glm::dvec4* lo, glm::dvec4* hi) {
    const glm::dvec4 &a = c.positions[i], &b = c.positions[(i + 1) % n];
    *lo = glm::min(a, b);
    *hi = glm::max(a, b);
  });
  return true;
}

std::shared_ptr<const BvhLinks> bvh_links(const Bvh4& b) {
  auto l = std::make_shared<BvhLinks>();
  l->parent.assign(b.nodes.size(), 0);
  l->leaf_of.assign(b.order.size(), 0);
  for (size_t i = 0; i < b.nodes.size(); ++i) {
    const BvhNode& n = b.nodes[i];
    if (n.count) {
      for (uint32_t k = n.first; k < n.first + n.count && k < b.order.size(); ++k)
        if (b.order[k] < l->leaf_of.size()) l->leaf_of[b.order[k]] = uint32_t(i);
    } else if (n.first < b.nodes.size() && i + 1 < b.nodes.size()) {
      l->parent[i + 1] = uint32_t(i);  // left child follows its parent
      l->parent[n.first] = uint32_t(i);
    }
  }
  return l;
}

std::shared_ptr<const VertexTriangles> vertex_triangle_lists(const Surface& s) {
  auto v = std::make_shared<VertexTriangles>();
  const size_t nv = s.positions.size();
  v->offsets.assign(nv + 1, 0);
  for (const glm::u32vec3& t : s.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < nv) ++v->offsets[t[k] + 1];
  for (size_t i = 0; i < nv; ++i) v->offsets[i + 1] += v->offsets[i];
  v->tris.resize(v->offsets[nv]);
  std::vector<uint32_t> at(v->offsets.begin(), v->offsets.end() - 1);
  for (uint32_t f = 0; f < s.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (s.triangles[f][k] < nv) v->tris[at[s.triangles[f][k]]++] = f;
  return v;
}

bool refit_surface_index_partial(SurfaceIndex& idx, const Surface& s, const BvhLinks& links,
                                 const VertexTriangles& vt, const uint32_t* moved, size_t moved_count) {
  RefitScratch scratch;
  return refit_surface_index_partial(idx, s, links, vt, moved, moved_count, scratch);
}

bool refit_surface_index_partial(SurfaceIndex& idx, const Surface& s, const BvhLinks& links,
                                 const VertexTriangles& vt, const uint32_t* moved, size_t moved_count,
                                 RefitScratch& scratch) {
  Bvh4& bvh = idx.bvh;
  const size_t nv = s.positions.size();
  if (bvh.order.size() != s.triangles.size() || links.leaf_of.size() != s.triangles.size() ||
      links.parent.size() != bvh.nodes.size() || vt.offsets.size() != nv + 1 || bvh.nodes.empty())
    return false;
  for (size_t i = 0; i < moved_count; ++i)
    if (moved[i] >= nv) return false;
  const LeafVertices* lv = leaf_vertices_for(bvh, s);
  if (!lv) return false;
  // The leaves to box again and all their ancestors, each once (a walk up stops at a node
  // already marked this round), then children before parents: in preorder a parent's
  // index is below its children's, so a descending sort.
  if (scratch.mark.size() != bvh.nodes.size()) scratch.mark.assign(bvh.nodes.size(), 0), scratch.round = 0;
  if (++scratch.round == 0) std::fill(scratch.mark.begin(), scratch.mark.end(), 0), scratch.round = 1;
  const uint32_t round = scratch.round;
  scratch.dirty.clear();
  for (size_t i = 0; i < moved_count; ++i)
    for (uint32_t k = vt.offsets[moved[i]]; k < vt.offsets[moved[i] + 1]; ++k)
      for (uint32_t n = links.leaf_of[vt.tris[k]]; scratch.mark[n] != round; n = links.parent[n]) {
        scratch.mark[n] = round;
        scratch.dirty.push_back(n);
        if (n == 0) break;
      }
  std::sort(scratch.dirty.begin(), scratch.dirty.end(), std::greater<uint32_t>());
  const SurfaceRebox r{bvh.nodes.data(), bvh.boxf.get(), lv->ids.data(), &s.positions.data()->x};
  for (uint32_t i : scratch.dirty) r.operator()<false>(i);
  return true;
}

Bvh4 copy_bvh4(const Bvh4& b) {
  Bvh4 out = b;
  const size_t floats = 8 * std::max<size_t>(1, b.nodes.size());
  out.boxf.reset(new float[floats]);  // the copy must not share (and so rewrite) the original's
  if (!b.nodes.empty()) std::memcpy(out.boxf.get(), b.boxf.get(), sizeof(float) * 8 * b.nodes.size());
  return out;
}

CurveIndex build_curve_index(const Curve& c) {
  CurveIndex idx;
  const size_t n = c.positions.size();
  const size_t segs = n < 2 ? 0 : (c.closed ? n : n - 1);
  std::vector<glm::dvec4> lo(segs), hi(segs);
  for (size_t i = 0; i < segs; ++i) {
    const glm::dvec4 &a = c.positions[i], &b = c.positions[(i + 1) % n];
    lo[i] = glm::min(a, b);
    hi[i] = glm::max(a, b);
  }
  idx.bvh = build_bvh4(lo, hi);
  idx.segment_count = uint32_t(segs);
  return idx;
}

// [SECTION] Cache

namespace {
template <class G, class I>
struct Cache {
  struct Entry {
    std::weak_ptr<const G> geometry;
    std::shared_ptr<const I> index;
  };
  std::mutex mutex;
  std::unordered_map<const G*, Entry> entries;

  template <class Build>
  std::shared_ptr<const I> get(const std::shared_ptr<const G>& g, Build&& build) {
    if (!g) return nullptr;
    std::lock_guard<std::mutex> lock(mutex);
    for (auto it = entries.begin(); it != entries.end();) {
      if (it->second.geometry.expired()) it = entries.erase(it);
      else ++it;
    }
    auto it = entries.find(g.get());
    if (it != entries.end()) return it->second.index;
    auto idx = std::make_shared<const I>(build(*g));
    entries[g.get()] = Entry{g, idx};
    return idx;
  }
};
template <class G, class I>
void put(Cache<G, I>& cache, const std::shared_ptr<const G>& g, std::shared_ptr<const I> idx) {
  if (!g || !idx) return;
  std::lock_guard<std::mutex> lock(cache.mutex);
  // Gone geometry's indexes go now (an edit's index is often a recycled buffer that waits
  // for its last holder).
  for (auto it = cache.entries.begin(); it != cache.entries.end();) {
    if (it->second.geometry.expired()) it = cache.entries.erase(it);
    else ++it;
  }
  cache.entries[g.get()] = typename Cache<G, I>::Entry{g, std::move(idx)};
}
Cache<Surface, SurfaceIndex>& surface_cache() {
  static Cache<Surface, SurfaceIndex> c;
  return c;
}
Cache<Curve, CurveIndex>& curve_cache() {
  static Cache<Curve, CurveIndex> c;
  return c;
}
}  // namespace

std::shared_ptr<const SurfaceIndex> surface_index_for(const std::shared_ptr<const Surface>& s) {
  return surface_cache().get(s, [](const Surface& x) { return build_surface_index(x); });
}
std::shared_ptr<const CurveIndex> curve_index_for(const std::shared_ptr<const Curve>& c) {
  return curve_cache().get(c, [](const Curve& x) { return build_curve_index(x); });
}
void adopt_surface_index(const std::shared_ptr<const Surface>& s, std::shared_ptr<const SurfaceIndex> idx) {
  put(surface_cache(), s, std::move(idx));
}
void adopt_curve_index(const std::shared_ptr<const Curve>& c, std::shared_ptr<const CurveIndex> idx) {
  put(curve_cache(), c, std::move(idx));
}

// [SECTION] Projection and primitives

QueryView make_query_view(const double* m, bool perspective, double eye_distance) {
  QueryView v;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      v.r[r][c] = m[r * 4 + c];
      v.abs_r[r][c] = std::abs(m[r * 4 + c]);
      v.col[c][r] = v.r[r][c];
      v.abs_col[c][r] = v.abs_r[r][c];
      v.colf[c][r] = r < 3 ? float(v.r[r][c]) : 0.0f;
      v.abs_colf[c][r] = r < 3 ? float(v.abs_r[r][c]) : 0.0f;
      if (r < 3) v.rowf[r][c] = float(v.r[r][c]);
    }
  v.perspective = perspective;
  v.eye = eye_distance;
  return v;
}

QueryView make_query_view(const View4& view) {
  double m[16];
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r) m[r * 4 + c] = view.rotation[c][r];
  return make_query_view(m, view.projection == Projection::Perspective, view.eye_distance);
}

void project_q(const QueryView& v, const double* p, double* out3, double* w) {
  double q[4];
  for (int r = 0; r < 4; ++r) q[r] = v.r[r][0] * p[0] + v.r[r][1] * p[1] + v.r[r][2] * p[2] + v.r[r][3] * p[3];
  double s = 1.0;
  if (v.perspective) s = v.eye / (v.eye - q[3]);
  out3[0] = q[0] * s, out3[1] = q[1] * s, out3[2] = q[2] * s;
  *w = q[3];
}

ViewShadow view_shadow(const Surface& s, const SurfaceIndex& idx, const QueryView& v) {
  const Bvh4& bvh = idx.bvh;
  const size_t nv = s.positions.size();
  ViewShadow out;
  std::vector<double>& q = out.vertices;  // shadow x, y, z and w per vertex
  q.resize(4 * nv);
  for (size_t i = 0; i < nv; ++i) {
    double* qi = &q[4 * i];
    project_q(v, &s.positions[i].x, qi, &qi[3]);
    // At or behind the 4D eye a perspective shadow has no finite box: keep the 4D bounds.
    if ((v.perspective && !(qi[3] < v.eye * (1 - 1e-9))) || !std::isfinite(qi[0]) || !std::isfinite(qi[1]) ||
        !std::isfinite(qi[2]))
      return {};
  }
  const size_t n = bvh.nodes.size();
  std::vector<float>& boxes = out.node_boxes;
  boxes.resize(8 * n);
  // Children come after their parent (left = this + 1, right = first): one backward pass.
  for (size_t at = n; at-- > 0;) {
    const BvhNode& node = bvh.nodes[at];
    float* b = &boxes[8 * at];
    if (node.count) {
      double lo[4] = {HUGE_VAL, HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[4] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
      for (uint32_t k = node.first; k < node.first + node.count; ++k) {
        const glm::u32vec3& t = s.triangles[bvh.order[k]];
        if (t.x >= nv || t.y >= nv || t.z >= nv) continue;  // a bad index: an empty box, as in the build
        for (int c = 0; c < 3; ++c)
          for (int a = 0; a < 4; ++a) lo[a] = std::min(lo[a], q[4 * t[c] + a]), hi[a] = std::max(hi[a], q[4 * t[c] + a]);
      }
      for (int a = 0; a < 4; ++a)
        if (lo[a] <= hi[a]) b[a] = float_down(lo[a]), b[4 + a] = float_up(hi[a]);
        else b[a] = HUGE_VALF, b[4 + a] = -HUGE_VALF;  // nothing in it: meets no query
    } else {
      const float *l = &boxes[8 * (at + 1)], *r = &boxes[8 * size_t(node.first)];
      for (int a = 0; a < 4; ++a) b[a] = std::min(l[a], r[a]), b[4 + a] = std::max(l[4 + a], r[4 + a]);
    }
  }
  return out;
}

void closest_on_triangle(const double* p, const double* a, const double* b, const double* c, double* bary) {
  geom::closest_on_triangle(p, a, b, c, bary);
}

double closest_on_segment(const double* p, const double* a, const double* b) {
  double ab[3], ap[3];
  for (int i = 0; i < 3; ++i) ab[i] = b[i] - a[i], ap[i] = p[i] - a[i];
  const double l2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
  if (!(l2 > 0)) return 0;
  return std::clamp((ab[0] * ap[0] + ab[1] * ap[1] + ab[2] * ap[2]) / l2, 0.0, 1.0);
}

namespace {
// The hit on triangle f from its projected corners q (shadow) and depths w.
void hit_from_projected(uint32_t f, const double (*q)[3], const double* w, const double* p, IndexHit* out) {
  IndexHit& h = *out;
  h.element = f;
  closest_on_triangle(p, q[0], q[1], q[2], h.bary);
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    h.position[i] = h.bary[0] * q[0][i] + h.bary[1] * q[1][i] + h.bary[2] * q[2][i];
    d2 += (h.position[i] - p[i]) * (h.position[i] - p[i]);
  }
  h.w = h.bary[0] * w[0] + h.bary[1] * w[1] + h.bary[2] * w[2];
  h.distance = std::sqrt(d2);
}
}  // namespace

IndexHit triangle_hit(const Surface& s, uint32_t f, const QueryView& v, const double* p) {
  const glm::u32vec3& tri = s.triangles[f];
  double q[3][3], w[3];
  for (int k = 0; k < 3; ++k) project_q(v, &s.positions[tri[k]].x, q[k], &w[k]);
  IndexHit h;
  hit_from_projected(f, q, w, p, &h);
  return h;
}

IndexHit segment_hit(const Curve& c, uint32_t seg, const QueryView& v, const double* p) {
  IndexHit h;
  h.element = seg;
  const size_t n = c.positions.size();
  double a[3], b[3], wa, wb;
  project_q(v, &c.positions[seg].x, a, &wa);
  project_q(v, &c.positions[(seg + 1) % n].x, b, &wb);
  const double t = closest_on_segment(p, a, b);
  h.bary[0] = 1 - t, h.bary[1] = t;
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    h.position[i] = a[i] + t * (b[i] - a[i]);
    d2 += (h.position[i] - p[i]) * (h.position[i] - p[i]);
  }
  h.w = wa + t * (wb - wa);
  h.distance = std::sqrt(d2);
  return h;
}

// [SECTION] Traversal

double node_lower_bound(const QueryView& v, const BvhNode& n, const double* p) {
  return std::sqrt(node_lower_bound2(v, n, p));
}

double node_lower_bound2(const QueryView& v, const BvhNode& n, const double* p) {
  double d2 = 0;
  if (!v.perspective) {
    for (int r = 0; r < 3; ++r) {
      const double c = v.r[r][0] * n.centre[0] + v.r[r][1] * n.centre[1] + v.r[r][2] * n.centre[2] +
                       v.r[r][3] * n.centre[3];
      const double h = v.abs_r[r][0] * n.half[0] + v.abs_r[r][1] * n.half[1] + v.abs_r[r][2] * n.half[2] +
                       v.abs_r[r][3] * n.half[3];
      const double e = std::abs(p[r] - c) - h;
      if (e > 0) d2 += e * e;
    }
    return d2;
  }
  // Perspective: the rotated box is [qc - qh, qc + qh] in R^4; x' = x d / (d - w) over it
  // is bounded by the products of the x and scale intervals.
  double qc[4], qh[4];
  for (int r = 0; r < 4; ++r) {
    qc[r] = v.r[r][0] * n.centre[0] + v.r[r][1] * n.centre[1] + v.r[r][2] * n.centre[2] + v.r[r][3] * n.centre[3];
    qh[r] = v.abs_r[r][0] * n.half[0] + v.abs_r[r][1] * n.half[1] + v.abs_r[r][2] * n.half[2] +
            v.abs_r[r][3] * n.half[3];
  }
  const double whi = qc[3] + qh[3], wlo = qc[3] - qh[3];
  if (whi >= v.eye * 0.999) return 0;  // reaches the eye: unbounded, always visit
  const double slo = v.eye / (v.eye - wlo), shi = v.eye / (v.eye - whi);
  for (int r = 0; r < 3; ++r) {
    const double xl = qc[r] - qh[r], xh = qc[r] + qh[r];
    const double a = xl * slo, b = xl * shi, c = xh * slo, d = xh * shi;
    const double lo = std::min(std::min(a, b), std::min(c, d)), hi = std::max(std::max(a, b), std::max(c, d));
    const double e = p[r] < lo ? lo - p[r] : (p[r] > hi ? p[r] - hi : 0.0);
    d2 += e * e;
  }
  return d2;
}

namespace {

constexpr int kStack = 192;  // > the deepest tree build_bvh4 makes (64 code bits + log2 n)

template <class Leaf>
bool closest_in(const Bvh4& bvh, const QueryView& v, const double* p, double max_distance, Leaf&& leaf,
                IndexHit* out) {
  if (bvh.nodes.empty()) return false;
  double best = max_distance, best2 = max_distance * max_distance;
  bool found = false;
  uint32_t stack[kStack];
  double bound[kStack];  // each entry's squared lower bound, computed once when pushed
  int top = 0;
  stack[top] = 0;
  bound[top++] = node_lower_bound2(v, bvh.nodes[0], p);
  while (top > 0) {
    --top;
    if (bound[top] > best2) continue;
    const BvhNode& n = bvh.nodes[stack[top]];
    if (n.count) {
      for (uint32_t i = n.first; i < n.first + n.count; ++i) {
        IndexHit h = leaf(bvh.order[i]);
        if (h.distance <= best) {
          best = h.distance;
          best2 = best * best;
          *out = h;
          found = true;
        }
      }
      continue;
    }
    const uint32_t l = uint32_t(&n - bvh.nodes.data()) + 1, r = n.first;
    const double dl = node_lower_bound2(v, bvh.nodes[l], p), dr = node_lower_bound2(v, bvh.nodes[r], p);
    if (top + 2 > kStack) continue;  // cannot happen for trees build_bvh4 makes
    // Nearer child last, so it is popped first.
    if (dl <= dr) {
      if (dr <= best2) stack[top] = r, bound[top++] = dr;
      if (dl <= best2) stack[top] = l, bound[top++] = dl;
    } else {
      if (dl <= best2) stack[top] = l, bound[top++] = dl;
      if (dr <= best2) stack[top] = r, bound[top++] = dr;
    }
  }
  return found;
}

// Orthographic lower bound, inlined into the traversal (the hot loop of points_within).
// The SSE2 form computes rows (0, 1) and (2, 3) in pairs, adding in the same order as the
// scalar form, so both give bit-identical bounds.
inline double ortho_bound2(const QueryView& v, const BvhNode& n, const double* p) {
#if defined(__SSE2__)
  __m128d c01 = _mm_setzero_pd(), c23 = _mm_setzero_pd(), h01 = _mm_setzero_pd(), h23 = _mm_setzero_pd();
  for (int k = 0; k < 4; ++k) {
    const __m128d ck = _mm_set1_pd(n.centre[k]), hk = _mm_set1_pd(n.half[k]);
    c01 = _mm_add_pd(c01, _mm_mul_pd(_mm_load_pd(&v.col[k][0]), ck));
    c23 = _mm_add_pd(c23, _mm_mul_pd(_mm_load_pd(&v.col[k][2]), ck));
    h01 = _mm_add_pd(h01, _mm_mul_pd(_mm_load_pd(&v.abs_col[k][0]), hk));
    h23 = _mm_add_pd(h23, _mm_mul_pd(_mm_load_pd(&v.abs_col[k][2]), hk));
  }
  const __m128d sign = _mm_set1_pd(-0.0), zero = _mm_setzero_pd();
  __m128d e01 = _mm_sub_pd(_mm_andnot_pd(sign, _mm_sub_pd(_mm_loadu_pd(p), c01)), h01);
  __m128d e23 = _mm_sub_pd(_mm_andnot_pd(sign, _mm_sub_pd(_mm_set_sd(p[2]), c23)), h23);
  e01 = _mm_max_pd(e01, zero);
  e23 = _mm_max_sd(e23, zero);
  e01 = _mm_mul_pd(e01, e01);
  e23 = _mm_mul_sd(e23, e23);
  const double d2 = _mm_cvtsd_f64(e01) + _mm_cvtsd_f64(_mm_unpackhi_pd(e01, e01));
  return d2 + _mm_cvtsd_f64(e23);
#else
  double d2 = 0;
  for (int r = 0; r < 3; ++r) {
    const double c = v.r[r][0] * n.centre[0] + v.r[r][1] * n.centre[1] + v.r[r][2] * n.centre[2] +
                     v.r[r][3] * n.centre[3];
    const double h = v.abs_r[r][0] * n.half[0] + v.abs_r[r][1] * n.half[1] + v.abs_r[r][2] * n.half[2] +
                     v.abs_r[r][3] * n.half[3];
    const double e = std::abs(p[r] - c) - h;
    if (e > 0) d2 += e * e;
  }
  return d2;
#endif
}

// Orthographic: can anything in n's box lie within radius of p? The box AABB test above,
// then a separating axis along p - R c: the projected box (a zonotope) reaches at most
// sum_k |(R^T d)_k| h_k along d, which is much tighter than its bounding box for an
// oblique view. Conservative: a small margin covers rounding.
inline bool ortho_may_reach(const QueryView& v, const BvhNode& n, const double* p, double radius2) {
  if (ortho_bound2(v, n, p) > radius2) return false;
  double d[3];
  for (int r = 0; r < 3; ++r)
    d[r] = p[r] - (v.r[r][0] * n.centre[0] + v.r[r][1] * n.centre[1] + v.r[r][2] * n.centre[2] +
                   v.r[r][3] * n.centre[3]);
  const double l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  double reach = 0;  // |d| times the zonotope's support along d
  for (int k = 0; k < 4; ++k) reach += std::abs(v.col[k][0] * d[0] + v.col[k][1] * d[1] + v.col[k][2] * d[2]) * n.half[k];
  const double gap = l2 - reach;  // |d| times the lower bound along d
  if (!(gap > 0)) return true;
  return gap * gap <= radius2 * l2 * (1 + 1e-9) + 1e-300;
}

#if defined(__SSE2__)
// Orthographic, in float: can anything in node i's box lie within radius of p? margin
// (added to every |p - c'| - h') covers float rounding in R, the boxes and the products.
inline bool ortho_may_reach_f(const QueryView& v, const float* box, __m128 pf, float margin, float radius2) {
  __m128 c = _mm_setzero_ps(), h = _mm_setzero_ps();
  for (int k = 0; k < 4; ++k) {
    c = _mm_add_ps(c, _mm_mul_ps(_mm_load_ps(v.colf[k]), _mm_set1_ps(box[k])));
    h = _mm_add_ps(h, _mm_mul_ps(_mm_load_ps(v.abs_colf[k]), _mm_set1_ps(box[4 + k])));
  }
  const __m128 sign = _mm_set1_ps(-0.0f);
  __m128 e = _mm_sub_ps(_mm_sub_ps(_mm_andnot_ps(sign, _mm_sub_ps(pf, c)), h), _mm_set1_ps(margin));
  e = _mm_max_ps(e, _mm_setzero_ps());
  e = _mm_mul_ps(e, e);
  alignas(16) float o[4];
  _mm_store_ps(o, e);
  if (o[0] + o[1] + o[2] > radius2) return false;  // lane 3: p, c', h' = 0, so e = 0
  // Separating axis along d = p - R c: the projected box (a zonotope) reaches at most
  // sum_k |(R^T u)_k| h_k along the unit u = d / |d|, much tighter than its bounding box
  // for an oblique view. Any direction gives a valid bound; 2 margins cover rounding.
  const __m128 d = _mm_sub_ps(pf, c);
  alignas(16) float dd[4];
  _mm_store_ps(dd, d);
  const float l2 = dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2];
  const __m128 u = _mm_add_ps(_mm_add_ps(_mm_mul_ps(_mm_load_ps(v.rowf[0]), _mm_set1_ps(dd[0])),
                                         _mm_mul_ps(_mm_load_ps(v.rowf[1]), _mm_set1_ps(dd[1]))),
                              _mm_mul_ps(_mm_load_ps(v.rowf[2]), _mm_set1_ps(dd[2])));
  alignas(16) float r[4];
  _mm_store_ps(r, _mm_mul_ps(_mm_andnot_ps(sign, u), _mm_loadu_ps(box + 4)));
  const float reach = (r[0] + r[1]) + (r[2] + r[3]);  // |d| times the support along u
  if (!(l2 > 0)) return true;
  const float len = std::sqrt(l2);
  const float lower = (l2 - reach) / len - 2 * margin;
  return !(lower > 0 && lower * lower > radius2);
}
#endif

// Children are tested before they are pushed (same visiting order as testing on pop: the
// right child is pushed first, the left popped first). Leaf(i, radius2) returns false for
// a primitive that cannot be within the radius, without computing its closest point.
// What a within-query leaves out and when it stops: hits whose w lies inside [lo, hi]
// (and whole subtrees whose w range does), and the search after `limit` hits.
struct WithinFilter {
  bool depth = false;
  double lo = 0, hi = 0;
  uint32_t limit = UINT32_MAX;
};

// True when every point of node n's 4D box has its w (row 3 of R: the same before the
// perspective division) inside [lo, hi].
inline bool node_w_inside(const QueryView& v, const BvhNode& n, double lo, double hi) {
  double c = 0, h = 0;
  for (int k = 0; k < 4; ++k) c += v.r[3][k] * n.centre[k], h += v.abs_r[3][k] * n.half[k];
  return c - h >= lo && c + h <= hi;
}

template <bool kPerspective, class Leaf>
uint32_t within_impl(const Bvh4& bvh, const QueryView& v, const double* p, double radius, Leaf&& leaf, HitSink sink,
                     void* ctx, const WithinFilter& filter, const float* view_boxes) {
  // view_boxes: the frame's ViewShadow::node_boxes, or null.
  const double radius2 = radius * radius;
  const BvhNode* nodes = bvh.nodes.data();
#if defined(__SSE2__)
  const bool use_f = !kPerspective && bvh.boxf != nullptr;
  // Float rounding: |error| < 1e-6 of the magnitudes involved (R entries <= 1, |c| + h of
  // any node <= the root's), so 1e-5 of them is ample.
  double extent = std::max({std::abs(p[0]), std::abs(p[1]), std::abs(p[2])});
  for (int k = 0; k < 4; ++k) extent = std::max(extent, std::abs(nodes[0].centre[k]) + nodes[0].half[k]);
  const float margin = float(1e-5 * 4 * extent + 1e-30);
  const float radius2f = float(radius2) * (1 + 1e-6f);
  const __m128 pf = _mm_set_ps(0.0f, float(p[2]), float(p[1]), float(p[0]));
  const float* boxf = bvh.boxf.get();
  auto reach = [&](uint32_t i) {
    if (kPerspective) return node_lower_bound2(v, nodes[i], p) <= radius2;
    if (use_f) return ortho_may_reach_f(v, boxf + 8 * size_t(i), pf, margin, radius2f);
    return ortho_may_reach(v, nodes[i], p, radius2);
  };
#else
  auto reach = [&](uint32_t i) {
    return kPerspective ? node_lower_bound2(v, nodes[i], p) <= radius2 : ortho_may_reach(v, nodes[i], p, radius2);
  };
#endif
  // A subtree wholly inside the depth window holds nothing to report.
  // The depth window's test reads the double node only where its float box's w range,
  // less twice the rounding margin (float boxes, R in float), could lie inside the
  // window: elsewhere the double test says no as well, so the same subtrees are skipped
  // without loading the node (most nodes a within-query meets are not inside).
  auto w_inside = [&](uint32_t i) {
#if defined(__SSE2__)
    if (use_f) {
      const float* b = boxf + 8 * size_t(i);
      double c = 0, h = 0;
      for (int k = 0; k < 4; ++k) c += v.r[3][k] * double(b[k]), h += v.abs_r[3][k] * double(b[4 + k]);
      const double m = 2.0 * double(margin);
      if (c - h + m < filter.lo || c + h - m > filter.hi) return false;
    }
#endif
    return node_w_inside(v, nodes[i], filter.lo, filter.hi);
  };
  auto visit_4d = [&](uint32_t i) { return reach(i) && !(filter.depth && w_inside(i)); };
  // With the frame's exact shadow boxes (view_shadow): a point-box distance and the
  // box's own w range. The boxes are rounded outwards, p's rounding is covered by 1e-6 of
  // its size.
  const float pxf[3] = {float(p[0]), float(p[1]), float(p[2])};
  const float slop = float(1e-6 * (std::abs(p[0]) + std::abs(p[1]) + std::abs(p[2]) + radius) + 1e-30);
  const float reach2 = (float(radius) + slop) * (float(radius) + slop);
  auto visit_boxes = [&](uint32_t i) {
    const float* b = view_boxes + 8 * size_t(i);
    float d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const float e = std::max(std::max(b[a] - pxf[a], pxf[a] - b[4 + a]), 0.0f);
      d2 += e * e;
    }
    if (d2 > reach2) return false;
    return !(filter.depth && b[3] >= filter.lo && b[7] <= filter.hi);
  };
  auto visit = [&](uint32_t i) { return view_boxes ? visit_boxes(i) : visit_4d(i); };
  if (filter.limit == 0 || !visit(0)) return 0;
  uint32_t found = 0;
  uint32_t stack[kStack];
  int top = 0;
  stack[top++] = 0;
  IndexHit h;
  while (top > 0) {
    const uint32_t at = stack[--top];
    const BvhNode& n = nodes[at];
    if (n.count) {
      for (uint32_t i = n.first; i < n.first + n.count; ++i) {
        if (!leaf(bvh.order[i], radius2, &h)) continue;
        if (h.distance > radius || (filter.depth && h.w >= filter.lo && h.w <= filter.hi)) continue;
        ++found;
        if (sink) sink(ctx, h);
        if (found >= filter.limit) return found;
      }
      continue;
    }
    if (top + 2 > kStack) continue;
    const uint32_t l = at + 1, r = n.first;
#if defined(__SSE2__)
    // The right child is popped after the left one's subtree: its node (first, count)
    // comes in meanwhile instead of on the chain of misses when it is popped.
    if (visit(r)) {
      stack[top++] = r;
      _mm_prefetch(reinterpret_cast<const char*>(nodes + r), _MM_HINT_T0);
      _mm_prefetch(reinterpret_cast<const char*>(nodes + r) + 64, _MM_HINT_T0);
    }
#else
    if (visit(r)) stack[top++] = r;
#endif
    if (visit(l)) stack[top++] = l;
  }
  return found;
}

template <class Leaf>
uint32_t within_in(const Bvh4& bvh, const QueryView& v, const double* p, double radius, Leaf&& leaf, HitSink sink,
                   void* ctx, const WithinFilter& filter = {}, const ViewShadow* shadow = nullptr) {
  const float* view_boxes = shadow ? shadow->node_boxes.data() : nullptr;
  if (bvh.nodes.empty()) return 0;
  return v.perspective ? within_impl<true>(bvh, v, p, radius, leaf, sink, ctx, filter, view_boxes)
                       : within_impl<false>(bvh, v, p, radius, leaf, sink, ctx, filter, view_boxes);
}

// Squared distance from p to the box of three points: a lower bound of the distance to
// their triangle (the closest point is a convex combination). The margin keeps rounding
// in the closest point from ever making this reject a hit the full test would keep.
inline bool box3_may_reach(const double (*q)[3], int count, const double* p, double radius2) {
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    double lo = q[0][i], hi = q[0][i];
    for (int k = 1; k < count; ++k) lo = std::min(lo, q[k][i]), hi = std::max(hi, q[k][i]);
    const double e = p[i] < lo ? lo - p[i] : (p[i] > hi ? p[i] - hi : 0.0);
    d2 += e * e;
  }
  return d2 <= radius2 * (1 + 1e-9) + 1e-300;
}

// The vertices one query has projected, direct-mapped by id: a leaf's triangles share
// about half their vertices (5.8 distinct of 11.4 a leaf at 1M triangles), and each one
// projected again is a position to load, cold in a real-time tick.
struct VertexMemo {
  static constexpr uint32_t kSlots = 32;
  uint32_t id[kSlots];
  double q[kSlots][4];
  VertexMemo() { std::fill(id, id + kSlots, kNoVertex); }
  void get(const QueryView& v, const Surface& s, uint32_t vid, double* q3, double* w) {
    const uint32_t h = (vid * 2654435761u) >> 27;
    if (id[h] != vid) {
      project_q(v, &s.positions[vid].x, q[h], &q[h][3]);
      id[h] = vid;
    }
    q3[0] = q[h][0], q3[1] = q[h][1], q3[2] = q[h][2], *w = q[h][3];
  }
};

// triangle_hit with early outs; the same result whenever it returns true. projected: the
// view's vertices (ViewShadow::vertices) or null to project here (through memo when given:
// the same values); w_window: when set, a triangle whose three vertices' w lie inside it
// (so every point of it does) is skipped.
bool triangle_hit_within(const Surface& s, uint32_t f, const QueryView& v, const double* projected, const double* p,
                         double radius2, const double* w_window, IndexHit* out, VertexMemo* memo = nullptr) {
  const glm::u32vec3& tri = s.triangles[f];
  double q[3][3], w[3];
  for (int k = 0; k < 3; ++k) {
    if (projected) {
      const double* c = projected + 4 * size_t(tri[k]);
      q[k][0] = c[0], q[k][1] = c[1], q[k][2] = c[2], w[k] = c[3];
    } else if (memo) {
      memo->get(v, s, tri[k], q[k], &w[k]);
    } else {
      project_q(v, &s.positions[tri[k]].x, q[k], &w[k]);
    }
  }
  if (w_window && std::min({w[0], w[1], w[2]}) >= w_window[0] && std::max({w[0], w[1], w[2]}) <= w_window[1])
    return false;
  if (!box3_may_reach(q, 3, p, radius2)) return false;
  hit_from_projected(f, q, w, p, out);
  return true;
}

}  // namespace

bool surface_closest(const Surface& s, const SurfaceIndex& idx, const QueryView& v, const double* p,
                     double max_distance, IndexHit* out) {
  return closest_in(idx.bvh, v, p, max_distance, [&](uint32_t f) { return triangle_hit(s, f, v, p); }, out);
}

bool curve_closest(const Curve& c, const CurveIndex& idx, const QueryView& v, const double* p, double max_distance,
                   IndexHit* out) {
  return closest_in(idx.bvh, v, p, max_distance, [&](uint32_t i) { return segment_hit(c, i, v, p); }, out);
}

uint32_t surface_within(const Surface& s, const SurfaceIndex& idx, const QueryView& v, const double* p, double radius,
                        HitSink sink, void* ctx, const ViewShadow* shadow) {
  const double* q = shadow ? shadow->vertices.data() : nullptr;
  return within_in(
      idx.bvh, v, p, radius,
      [&](uint32_t f, double r2, IndexHit* h) { return triangle_hit_within(s, f, v, q, p, r2, nullptr, h); }, sink, ctx,
      WithinFilter{}, shadow);
}

uint32_t curve_within(const Curve& c, const CurveIndex& idx, const QueryView& v, const double* p, double radius,
                      HitSink sink, void* ctx) {
  return within_in(
      idx.bvh, v, p, radius,
      [&](uint32_t i, double, IndexHit* h) {
        *h = segment_hit(c, i, v, p);
        return true;
      },
      sink, ctx);
}

uint32_t surface_within_outside_depth(const Surface& s, const SurfaceIndex& idx, const QueryView& v, const double* p,
                                      double radius, double w_lo, double w_hi, uint32_t limit, HitSink sink, void* ctx,
                                      const ViewShadow* shadow) {
  const double* q = shadow ? shadow->vertices.data() : nullptr;
  const double window[2] = {w_lo, w_hi};
  VertexMemo memo;
  return within_in(
      idx.bvh, v, p, radius,
      [&](uint32_t f, double r2, IndexHit* h) { return triangle_hit_within(s, f, v, q, p, r2, window, h, &memo); },
      sink,
      ctx, WithinFilter{true, w_lo, w_hi, limit}, shadow);
}

uint32_t curve_within_outside_depth(const Curve& c, const CurveIndex& idx, const QueryView& v, const double* p,
                                    double radius, double w_lo, double w_hi, uint32_t limit, HitSink sink, void* ctx) {
  return within_in(
      idx.bvh, v, p, radius,
      [&](uint32_t i, double, IndexHit* h) {
        *h = segment_hit(c, i, v, p);
        return true;
      },
      sink, ctx, WithinFilter{true, w_lo, w_hi, limit});
}

}  // namespace sb::core
