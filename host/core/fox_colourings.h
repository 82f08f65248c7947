// Fox n-colourings of a knot group presentation, and the colours the colouring mode paints
// them with: one owner for both, shared by knot diagrams (knots/colourings.h: one colour
// per arc, one relation per crossing) and broken surface diagrams (surface_diagram.h: one
// colour per sheet, one relation per double-curve piece).
//
// A colouring gives each generator a colour in Z_n such that 2 c(over) = c(back) + c(front)
// at every relation (the Wirtinger relation x_front = x_over x_back x_over^-1 read in the
// dihedral group of order 2n). The colourings form a vector space over Z_n, n prime, that
// always holds the n constant ones; a non-constant one proves the knot (or surface) knotted.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace sb::core {

// 2 c(over) = c(back) + c(front) (mod n). For a knot diagram back and front are the two
// under-arcs (incoming and outgoing); for a surface the two sides of the broken sheet.
struct FoxRelation {
  uint32_t over, back, front;
  bool operator<(const FoxRelation& o) const;
  bool operator==(const FoxRelation& o) const = default;
};

struct FoxColourings {
  int n = 0;               // the modulus (a prime)
  int dimension = 0;       // the colourings form Z_n^dimension (1: only the n constant ones)
  unsigned long long count = 0;  // n^dimension (saturated at ULLONG_MAX)
  // Per generator: a colouring that is not constant on some part (see fox_colourings);
  // empty if every colouring is constant on each part.
  std::vector<int> example;
};

// Relations that identify two generators outright, 2 c(o) = c(o) + c(f) (over = back:
// the group relation says x_front = x_over) and its mirror, and with odd_modulus also
// 2 c(o) = 2 c(b) (back = front: over = back for an odd n), merged away: *relations
// becomes the remaining relations over the merged generators, sorted and distinct.
// Returns the merged generator of each generator and, in *count, how many there are.
// The elimination (and the surface's Alexander matrix) then works on far fewer unknowns:
// a diagram's kinks, and a coarse mesh's many small sheets near its triple points, are
// tied to their neighbours by such relations.
std::vector<uint32_t> merge_trivial_relations(std::vector<FoxRelation>* relations, size_t generators,
                                              bool odd_modulus, size_t* count);

// The colourings mod prime n (3 <= n <= 251) of `generators` generators under the
// relations (indices < generators): the null space of 2 over - back - front over Z_n, by
// Gaussian elimination after merging the generators that relations identify outright.
// generators == 0: dimension 0, count 1. part: per generator, the piece it belongs to (a
// link's component), or empty for one piece. A colouring constant on each piece proves
// nothing a picture should claim (a k-component unlink has n^k of them), so the example
// is one that is not.
FoxColourings fox_colourings(const std::vector<FoxRelation>& relations, size_t generators, int n,
                             const std::vector<uint32_t>& part = {});

// The colourings for n = 3, 5, 7, in that order: what the workbench reports and paints.
std::vector<FoxColourings> fox_colourings_3_5_7(const std::vector<FoxRelation>& relations, size_t generators,
                                                const std::vector<uint32_t>& part = {});

// The first of these with an example colouring (the smallest n that has one), or null.
const FoxColourings* first_nontrivial(const std::vector<FoxColourings>& colourings);

// "3-colourings 9 (3^2), 5-colourings 5, 7-colourings 7": the counts as --info says them.
std::string colourings_summary(const std::vector<FoxColourings>& colourings);

// The colour (RGB in [0,1]) that the colouring mode paints colour c of n with.
glm::vec3 fox_colour(int c, int n);

}  // namespace sb::core
