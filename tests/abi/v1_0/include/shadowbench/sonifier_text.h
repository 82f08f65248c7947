// Optional extension of a sonifier: a line of text for the host's status bar (e.g. the
// Gauss code gauss_narrator builds as the probe traverses a knot, thesis 6.3). A host
// asks for it with ISonifier::query_interface(SB_INTERFACE_SONIFIER_TEXT); a sonifier
// without text returns null. Not part of shadowbench.h: include it where it is used.
#pragma once

#define SB_INTERFACE_SONIFIER_TEXT "sb.sonifier_text.v1"

namespace sb {

class ISonifierText {
 public:
  // [main] UTF-8, never null ("" when there is nothing to show); valid until the next
  // call into the sonifier.
  virtual const char* text() noexcept = 0;

 protected:
  ~ISonifierText() = default;
};

}  // namespace sb
