// Stable LSD radix sort and outward float rounding: the building blocks the shadow index
// and the surface self-intersection broad phase share. Internal to host/core.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace sb::core {

// Sorts a stably by bits [lo_bit, hi_bit) of key(element) (a uint64_t), tmp as scratch
// (resized here). 11-bit digits keep the 2048 counters of a digit in L1; every digit's
// histogram comes from one read of the input, and a digit equal in every key costs no
// pass. Elements with equal keys keep their order.
template <class T, class Key>
void radix_sort(std::vector<T>& a, std::vector<T>& tmp, int lo_bit, int hi_bit, Key key) {
  constexpr int DIGIT = 11, MAX_DIGITS = (64 + DIGIT - 1) / DIGIT;
  constexpr uint64_t MASK = (uint64_t(1) << DIGIT) - 1;
  const size_t n = a.size();
  if (n < 2 || hi_bit <= lo_bit) return;
  const int digits = (hi_bit - lo_bit + DIGIT - 1) / DIGIT;
  const uint64_t key_mask = hi_bit - lo_bit >= 64 ? ~uint64_t(0) : (uint64_t(1) << (hi_bit - lo_bit)) - 1;
  auto sort_key = [&](const T& x) { return (uint64_t(key(x)) >> lo_bit) & key_mask; };
  // Per thread, so that sorting on a worker thread maps no fresh pages each call.
  static thread_local std::array<std::array<uint32_t, MASK + 1>, MAX_DIGITS> count;
  for (int d = 0; d < digits; ++d) count[d].fill(0);
  for (const T& x : a) {
    const uint64_t k = sort_key(x);
    for (int d = 0; d < digits; ++d) ++count[d][(k >> (DIGIT * d)) & MASK];
  }
  tmp.resize(n);
  for (int d = 0; d < digits; ++d) {
    const int shift = DIGIT * d;
    uint32_t sum = 0;
    bool constant = false;
    for (uint32_t& c : count[d]) {
      constant |= c == n;
      const uint32_t t = c;
      c = sum;
      sum += t;
    }
    if (constant) continue;  // every key has the same digit: the order stays
    uint32_t* slot = count[d].data();
    for (const T& x : a) tmp[slot[(sort_key(x) >> shift) & MASK]++] = x;
    a.swap(tmp);
  }
}

// A double rounded down / up to a float: a float box holds its double box, so a test on
// float boxes never misses an overlap (exact tests decide afterwards). Nudging by 2^-22
// relative (four times the float rounding error) and 1e-37 absolute (subnormals) before
// converting is branch-free and always enough.
inline float float_down(double x) { return float(x - std::abs(x) * 0x1p-22 - 1e-37); }  // <= x
inline float float_up(double x) { return float(x + std::abs(x) * 0x1p-22 + 1e-37); }    // >= x

}  // namespace sb::core
