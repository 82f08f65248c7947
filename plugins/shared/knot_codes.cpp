#include "knot_codes.h"

#include <cctype>
#include <map>
#include <sstream>

#include <link/link.h>

namespace sb::knots {

namespace {

std::string shown(const std::string& code) { return code.size() <= 80 ? code : code.substr(0, 77) + "..."; }

// "PD[X[1, 5, 2, 4], ...]": every four integers are a crossing.
std::vector<std::array<int, 4>> pd_tuples(const std::string& text) {
  std::vector<std::array<int, 4>> out;
  std::vector<int> v;
  for (size_t i = 0; i < text.size();) {
    if (std::isdigit(static_cast<unsigned char>(text[i]))) {
      size_t j = i;
      while (j < text.size() && std::isdigit(static_cast<unsigned char>(text[j]))) ++j;
      v.push_back(std::stoi(text.substr(i, j - i)));
      i = j;
    } else {
      ++i;
    }
  }
  for (size_t i = 0; i + 3 < v.size(); i += 4) out.push_back({v[i], v[i + 1], v[i + 2], v[i + 3]});
  return out;
}

void fill(const regina::Link& l, LinkCode* out) {
  out->pd = pd_tuples(l.pd());
  out->components = static_cast<uint32_t>(l.countComponents());
  uint32_t unknots = 0;
  for (size_t i = 0; i < l.countComponents(); ++i)
    if (!l.component(i)) ++unknots;
  out->unknots = unknots;
}

}  // namespace

bool read_link_code(const std::string& code, bool knot_only, LinkCode* out, std::string* error) {
  std::string kind;
  bool all_alpha = true, has_digit = false;
  for (char ch : code) {
    if (std::isdigit(static_cast<unsigned char>(ch))) has_digit = true;
    if (!std::isalpha(static_cast<unsigned char>(ch)) && !std::isspace(static_cast<unsigned char>(ch))) all_alpha = false;
  }
  if (code.find_first_not_of(" \t\r\n") == std::string::npos) {
    if (error) *error = "the code is empty (give a PD, DT or Gauss code)";
    return false;
  }
  if (code.size() > CODE_MAX_CHARS) {
    if (error)
      *error = "code '" + shown(code) + "' is " + std::to_string(code.size()) + " characters long, over the limit of " +
               std::to_string(CODE_MAX_CHARS);
    return false;
  }
  if (code.find('[') != std::string::npos || code.find('(') != std::string::npos) {
    kind = "PD";
  } else if (code.find('<') != std::string::npos || code.find('>') != std::string::npos) {
    kind = "oriented Gauss";
  } else if (all_alpha && !has_digit) {
    kind = "DT";
  } else {
    // Numbers: a Gauss code names each crossing twice, a DT code each even number once.
    std::istringstream in(code);
    std::map<unsigned long, int> seen;
    for (std::string t; in >> t;) {
      try {
        const long v = std::stol(t);
        seen[v < 0 ? 0ul - static_cast<unsigned long>(v) : static_cast<unsigned long>(v)]++;  // labs(LONG_MIN) overflows
      } catch (...) {
        if (error) *error = "code '" + shown(code) + "': '" + t + "' is not a number, and the code is not PD text";
        return false;
      }
    }
    bool twice = !seen.empty();
    for (const auto& [k, c] : seen) twice = twice && c == 2;
    kind = twice ? "Gauss" : "DT";
  }
  try {
    regina::Link l = kind == "PD"               ? regina::Link::fromPD(code)
                     : kind == "DT"             ? regina::Link::fromDT(code)
                     : kind == "Gauss"          ? regina::Link::fromGauss(code)
                                                : regina::Link::fromOrientedGauss(code);
    if (l.size() > CODE_MAX_CROSSINGS) {
      if (error)
        *error = "code '" + shown(code) + "' (read as a " + kind + " code) has " + std::to_string(l.size()) +
                 " crossings, over the limit of " + std::to_string(CODE_MAX_CROSSINGS);
      return false;
    }
    if (knot_only && l.countComponents() != 1) {
      if (error)
        *error = "code '" + shown(code) + "' (read as a " + kind + " code) is a link of " +
                 std::to_string(l.countComponents()) + " components, not a knot (use link:code=)";
      return false;
    }
    fill(l, out);
    out->read_as = kind;
    return true;
  } catch (const std::exception& e) {
    if (error) *error = "code '" + shown(code) + "' (read as a " + kind + " code) is refused: " + e.what();
    return false;
  }
}

bool census_diagram(const std::string& dt, bool mirror, LinkCode* out, std::string* error) {
  try {
    regina::Link l = regina::Link::fromDT(dt);
    if (mirror) l.reflect();
    fill(l, out);
    out->read_as = "DT";
    return true;
  } catch (const std::exception& e) {
    if (error) *error = "census DT code '" + shown(dt) + "' is refused: " + e.what();
    return false;
  }
}

}  // namespace sb::knots
