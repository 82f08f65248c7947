// make_knot_census: writes the knot table the workbench names and builds knots from,
// from Regina's knot census (Debian regina-normal's knot-census.rga, all 59,937 prime
// knots to 14 crossings) and the Rolfsen table's braid words (rolfsen_braids.txt).
//
//   make_knot_census CENSUS.rga ROLFSEN_BRAIDS.txt OUT.tsv
//
// The lookup keys (Jones, Alexander) are computed by the workbench's own code
// (host/core/knots), the same code that names a view, so a key found in a view is a key
// in the table by construction; tests check them against Regina. Each Rolfsen name is
// matched to its census knot by crossing number, HOMFLY-PT (up to mirror image) and, where
// that leaves more than one, hyperbolic volume; anything but exactly one match fails the
// build. The format is described in docs/KNOT_CENSUS.md.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <link/link.h>
#include <packet/packet.h>
#include <snappea/snappeatriangulation.h>

#include "core/knots/knot_diagram.h"
#include "knot_census.h"

namespace {

using sb::core::knots::Polynomial;

struct Entry {
  std::string name, dt_name, dt;
  int crossings = 0;
  std::string kind;  // "ah", "nt", ... from Regina's name: alternating or not, hyperbolic/torus/satellite
  Polynomial jones, alexander;
  regina::Link link;
};

std::string homfly_text(const regina::Link& l) { return regina::Link(l).homflyAZ().str("a", "z"); }

double volume(const regina::Link& l) {
  regina::SnapPeaTriangulation s(l.complement());
  return s.isNull() ? 0.0 : s.volume();
}

std::string key(const Polynomial& p) { return sb::knots::key_text(p.min_power, p.coeffs); }

int fail(const std::string& why) {
  std::cerr << "make_knot_census: " << why << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) return fail("usage: make_knot_census CENSUS.rga ROLFSEN_BRAIDS.txt OUT.tsv");
  std::shared_ptr<regina::Packet> root = regina::open(argv[1]);
  if (!root) return fail(std::string(argv[1]) + ": not a Regina data file Regina can read");

  std::vector<Entry> census;
  for (std::shared_ptr<regina::Packet> p = root; (p = p->nextTreePacket());) {
    if (p->type() != regina::PACKET_LINK) continue;
    const auto& link = static_cast<const regina::PacketOf<regina::Link>&>(*p);
    Entry e;
    // Labels read "10ah_5 (DT: 10a_117)" to 12 crossings, "13ah_0001" beyond.
    const std::string label = p->label();
    const size_t sp = label.find(' ');
    e.name = label.substr(0, sp);
    if (const size_t dt = label.find("(DT: "); dt != std::string::npos)
      e.dt_name = label.substr(dt + 5, label.find(')', dt) - dt - 5);
    const size_t us = e.name.find('_');
    size_t digits = 0;
    while (digits < us && std::isdigit(static_cast<unsigned char>(e.name[digits]))) ++digits;
    e.crossings = std::stoi(e.name.substr(0, digits));
    e.kind = e.name.substr(digits, us - digits);
    e.link = link;
    if (static_cast<int>(link.size()) != e.crossings || link.countComponents() != 1)
      return fail(label + ": not a one-component diagram of " + std::to_string(e.crossings) + " crossings");
    e.dt = link.dt();
    std::string err;
    const auto d = sb::core::knots::diagram_from_pd(link.pd(), &err);
    if (!d) return fail(label + ": its PD code does not parse: " + err);
    e.jones = sb::core::knots::jones(*d);
    e.alexander = sb::core::knots::alexander(*d);
    census.push_back(std::move(e));
  }
  if (census.size() < 1000) return fail(std::string(argv[1]) + ": only " + std::to_string(census.size()) + " knots");

  // Rolfsen names: braid word -> PD -> Regina; matched by HOMFLY-PT and volume.
  std::ifstream braids(argv[2]);
  if (!braids) return fail(std::string(argv[2]) + ": cannot be read");
  std::map<std::string, std::vector<size_t>> by_homfly;  // HOMFLY text -> census indices (to 10 crossings)
  for (size_t i = 0; i < census.size() && census[i].crossings <= 10; ++i) by_homfly[homfly_text(census[i].link)].push_back(i);
  std::vector<std::pair<std::string, size_t>> rolfsen;
  std::map<size_t, std::string> used;
  std::string line;
  int line_no = 0;
  while (std::getline(braids, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string name;
    int strands = 0;
    std::vector<int> word;
    in >> name >> strands;
    for (int g; in >> g;) word.push_back(g);
    const std::string where = std::string(argv[2]) + ":" + std::to_string(line_no) + ": " + name;
    std::string err;
    const std::string pd = sb::knots::pd_from_braid(strands, word, &err);
    if (pd.empty()) return fail(where + ": " + err);
    regina::Link l = regina::Link::fromPD(pd);
    regina::Link m = l;
    m.reflect();
    const int n = std::stoi(name.substr(0, name.find('_')));
    std::vector<size_t> found;
    for (const regina::Link* v : {&l, &m})
      if (auto it = by_homfly.find(homfly_text(*v)); it != by_homfly.end())
        for (size_t i : it->second)
          if (census[i].crossings == n && std::find(found.begin(), found.end(), i) == found.end()) found.push_back(i);
    if (found.size() > 1) {
      const double v = volume(l);
      std::vector<size_t> same;
      for (size_t i : found)
        if (std::abs(volume(census[i].link) - v) < 1e-6) same.push_back(i);
      found = same;
    }
    if (found.size() != 1)
      return fail(where + ": matches " + std::to_string(found.size()) + " census knots (expected exactly one)");
    if (auto u = used.find(found[0]); u != used.end())
      return fail(where + ": matches " + census[found[0]].name + ", already matched by " + u->second);
    used[found[0]] = name;
    rolfsen.emplace_back(name, found[0]);
  }

  std::ofstream out(argv[3]);
  out << "# Shadowbench knot table, generated by tools/knot_census/make_knot_census from\n"
         "# Regina's knot census (" << argv[1] << ") and " << argv[2] << ".\n"
         "# knot <name> <dt name or -> <kind> <jones> <alexander> <dt code>\n"
         "# rolfsen <name> <census name>\n";
  for (const Entry& e : census)
    out << "knot\t" << e.name << "\t" << (e.dt_name.empty() ? "-" : e.dt_name) << "\t" << e.kind << "\t"
        << key(e.jones) << "\t" << key(e.alexander) << "\t" << e.dt << "\n";
  for (const auto& [name, i] : rolfsen) out << "rolfsen\t" << name << "\t" << census[i].name << "\n";
  if (!out) return fail(std::string(argv[3]) + ": cannot be written");
  std::cout << "make_knot_census: " << census.size() << " census knots, " << rolfsen.size() << " Rolfsen names\n";
  return 0;
}
