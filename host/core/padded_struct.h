// A struct handed to a plugin to fill, followed by slack the plugin must leave untouched.
// A plugin that writes past the struct (built against a wrong header, or hostile) then
// writes into the slack rather than over the host's stack, and wrote_past() says so, so
// the host can refuse what it wrote and stop trusting the plugin. No allocation: fit for
// the haptic thread (zeroing and checking the slack costs a few dozen word operations).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include <shadowbench/abi.h>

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

// Has fill (a plugin call) fill a zeroed T whose struct_size is set, with slack after it,
// and copies the result to *out: the call's status, or SB_ERR_SIZE (with *out zeroed) when
// it wrote past the struct. For main-thread calls such as IDevice::capabilities and
// IParameters::info, whose structs the host keeps on its stack.
template <class T, class Fill>
int32_t fill_padded(T* out, Fill&& fill) {
  PaddedStruct<T> buf;
  buf.clear();
  buf.value.struct_size = sizeof(T);
  const int32_t rc = fill(&buf.value);
  if (buf.wrote_past()) {
    *out = T{};
    out->struct_size = sizeof(T);
    return SB_ERR_SIZE;
  }
  *out = buf.value;
  return rc;
}

}  // namespace sb::core
