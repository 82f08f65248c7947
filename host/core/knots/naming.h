// Naming a diagram: which census knot it is, said only as far as the invariants show it.
//
// The fast invariants (our Jones and Alexander, host/core/knots/invariants.cpp) pick the
// candidates from the census table (plugins/shared/knot_census.h) in both chiralities;
// Regina's engine then simplifies the diagram (Reidemeister moves), computes HOMFLY-PT
// and, where candidates remain, hyperbolic volumes, and the verdict says exactly what is
// known: one knot and its chirality, "one of ..." with what the candidates share, or
// "not a prime knot of up to 14 crossings". [main] and background threads.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "knot_diagram.h"

namespace sb::core::knots {

struct KnotIdentity {
  uint32_t components = 0;
  std::optional<long long> determinant;  // |Delta(-1)| for knots, |V(-1)| for links
  std::optional<int> signature;          // knots::signature of the view's diagram (right trefoil -2)
  std::string homfly;                    // Regina's HOMFLY-PT in (a, z), e.g. "-a^-4 + a^-2 z^2 + 2 a^-2"
  uint32_t simplified_crossings = 0;     // after Regina's Reidemeister simplification
  std::string simplified_pd;             // that diagram's PD code ("" for no crossings)
  // Knots: the census knot when the invariants single one out.
  std::string name;                      // the name a reader knows (Rolfsen, DT, else Regina's)
  std::string census_name;               // Regina's census name ("10ah_5")
  bool mirror = false;                   // the mirror image of the census diagram's chirality
  bool chirality_known = true;           // false when the invariants equal the mirror image's
  std::vector<std::string> candidates;   // when more than one census knot fits
  std::optional<double> volume;          // hyperbolic volume of the named knot's complement
  // A composite knot: its factors as named ("3_1", "3_1 (mirror image)", "one of ..."),
  // when the simplified diagram splits along a circle meeting it twice.
  std::vector<std::string> factors;
  std::string verdict;                   // the sentence: "5_2", "5_2 (mirror image)", "one of ...", ...
  // Links: linking numbers of component pairs (i < j), in the order (0,1), (0,2), ..., (1,2), ...
  std::vector<int> linking;
  std::string error;                     // why Regina's part is missing, if it is
};

// Identifies an analysed diagram with its Jones polynomial (and Alexander for knots)
// against the census at census_path. with_volume: also the named knot's volume (SnapPea,
// up to ~30 ms the first time per knot, then kept). with_regina false: the fast path, our
// Jones and Alexander only (no simplification, no HOMFLY-PT: candidates they leave stay
// candidates). Never throws.
KnotIdentity identify_diagram(const KnotDiagram& d, const Polynomial& jones, const std::optional<Polynomial>& alexander,
                              const std::string& census_path, bool with_volume = true, bool with_regina = true);

// A connected-sum decomposition of a knot diagram: a circle meeting it in two edges, both
// sides holding crossings, seen as a word of the walk along the knot that holds both
// passages of each of its crossings. The two factors' PD codes (each side closed up, edges
// relabelled along it), or nullopt when the diagram shows none.
std::optional<std::pair<std::string, std::string>> connected_sum_cut(const KnotDiagram& d);

// Regina's Jones and HOMFLY-PT (a, z) of PD text: the cross-check for our own code.
std::string regina_homfly(const std::string& pd);
Polynomial regina_jones(const std::string& pd);

}  // namespace sb::core::knots
