// knot_census: the knot table generated from Regina's census of the 59,937 prime knots to
// 14 crossings (tools/knot_census; format in docs/KNOT_CENSUS.md): names (Regina's
// "10ah_5" and "13nh_0042", the DT names "10a_117" to 12 crossings, Rolfsen's "10_161"
// to 10), DT codes to build each knot from, and its Jones and Alexander polynomials as
// lookup keys. Standard library only: the `knot` plugin and the host share it.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

namespace sb::knots {

struct CensusKnot {
  std::string name;       // Regina's census name, e.g. "10ah_5"
  std::string dt_name;    // Dowker-Thistlethwaite (KnotInfo/Knotscape) name, e.g. "10a_117"; empty beyond 12 crossings
  std::string rolfsen;    // Rolfsen name to 10 crossings ("10_161"), else empty
  std::string kind;       // "ah", "at", "nh", "nt", "ns": (non-)alternating; hyperbolic, torus or satellite
  int crossings = 0;
  std::string jones_key;      // Jones in x = t^(1/2), key_text form, of this chirality
  std::string alexander_key;  // Alexander, symmetric, positive leading coefficient
  std::string dt;             // Regina's DT code of the census diagram, e.g. "4 6 2"
  bool hyperbolic() const { return kind.size() > 1 && kind[1] == 'h'; }
  // The name a reader knows: Rolfsen's, else the DT name, else Regina's.
  const std::string& display_name() const { return !rolfsen.empty() ? rolfsen : !dt_name.empty() ? dt_name : name; }
};

class KnotCensus {
 public:
  // Reads a table once per path for the life of the process (the file does not change
  // under a session). Null and *error (a sentence naming the file, line and reason) when
  // it cannot be read. [any thread]
  static std::shared_ptr<const KnotCensus> load(const std::string& path, std::string* error);

  const std::vector<CensusKnot>& knots() const { return knots_; }
  // By any of its names ("0_1" and "unknot" are not in the census: null, no error).
  // Null and *error saying why (unknown name, Rolfsen numbering to 10_165, ...) otherwise.
  const CensusKnot* find(const std::string& name, std::string* error) const;
  // The knots whose keys are these (one chirality: the caller asks again with the mirror's Jones).
  std::vector<const CensusKnot*> with_keys(const std::string& jones_key, const std::string& alexander_key) const;

 private:
  std::vector<CensusKnot> knots_;
  std::unordered_map<std::string, size_t> by_name_;
  std::unordered_multimap<std::string, size_t> by_keys_;
};

// Where the table is: <assets_dir>/knots/census.tsv when there (an installed tree), else
// the build tree's generated copy.
std::string census_path(const std::string& assets_dir);

// A polynomial (lowest power, coefficients) as a key: "min:c0,c1,..." ("0:" for zero).
std::string key_text(int min_power, const std::vector<long long>& coeffs);

// PD text ("PD[X[..], ...]", Regina's and KnotInfo's convention) of the closure of a braid
// on `strands` strands; word holds i for sigma_i (a positive crossing) and -i for its
// inverse. Edge labels run consecutively along each component. Empty and *error when a
// generator is out of range.
std::string pd_from_braid(int strands, const std::vector<int>& word, std::string* error);

}  // namespace sb::knots
