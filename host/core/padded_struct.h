// A struct handed to a plugin to fill, followed by slack the plugin must leave untouched.
// A plugin that writes past the struct (built against a wrong header, or hostile) then
// writes into the slack rather than over the host's stack, and wrote_past() says so, so
// the host can refuse what it wrote and stop trusting the plugin. No allocation: fit for
// the haptic thread (zeroing and checking the slack costs a few dozen word operations).
#pragma once

#include <cstddef>
#include <cstring>

namespace sb::core {

template <class T, size_t SLACK = 256>
struct PaddedStruct {
  T value;
  unsigned char slack[SLACK];

  // Zero-fills the struct and the slack; the caller sets value.struct_size.
  void clear() { std::memset(static_cast<void*>(this), 0, sizeof *this); }
  bool wrote_past() const {
    unsigned char any = 0;
    for (unsigned char b : slack) any |= b;
    return any != 0;
  }
};

}  // namespace sb::core
