// knot_codes: PD, DT and Gauss codes, as Regina writes them, read by Regina's engine
// (Link::fromPD, fromDT, fromGauss, fromOrientedGauss), which also checks that a code is
// realisable as a planar diagram. Shared by the `knot` and `link` plugins; it links
// Debian's libregina-engine (GPL-2.0-or-later, see docs/DEPENDENCIES.md).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace sb::knots {

struct LinkCode {
  std::vector<std::array<int, 4>> pd;  // Regina's PD tuples (counterclockwise from the incoming under-strand)
  uint32_t components = 0;             // including crossingless ones
  uint32_t unknots = 0;                // crossingless components (not in the PD tuples)
  std::string read_as;                 // "PD", "DT", "Gauss" or "oriented Gauss"
};

// What a code may ask for: the curve is laid out in time about quadratic in the crossings
// (300: about a second), so a pasted or generated code cannot stall a scene's build.
constexpr size_t CODE_MAX_CHARS = 65536;
constexpr size_t CODE_MAX_CROSSINGS = 300;

// Reads a code of any of the four kinds (told apart by their text). knot_only refuses
// links. False and *error: a sentence naming the code and the reason (a code longer than
// CODE_MAX_CHARS or with more than CODE_MAX_CROSSINGS crossings is refused).
bool read_link_code(const std::string& code, bool knot_only, LinkCode* out, std::string* error);

// The census diagram from its DT code, or its mirror image.
bool census_diagram(const std::string& dt, bool mirror, LinkCode* out, std::string* error);

}  // namespace sb::knots
