#include "diagram_drawing.h"

#include "colourings.h"

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>

#include "core/knots/knot_diagram.h"
#include "knot_builder.h"

namespace sb::core::knots {

namespace {

std::shared_ptr<const DiagramDrawing> make_drawing(const std::string& pd_text, std::string* error) {
  const auto d = diagram_from_pd(pd_text, error);
  if (!d) return nullptr;
  const uint32_t n = static_cast<uint32_t>(d->pd_tuples.size());
  sb::knots::BuiltLink built;
  // Components without crossings are not in a PD code: a crossingless diagram is one circle.
  if (!sb::knots::build_from_pd(d->pd_tuples, n == 0 ? 1 : 0, 40 * n + 64, &built, error)) return nullptr;
  auto out = std::make_shared<DiagramDrawing>();
  std::vector<const Curve*> curves;
  for (const auto& xyz : built.components) {
    Curve c;
    c.closed = true;
    for (size_t i = 0; i + 2 < xyz.size(); i += 3) c.positions.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2], 0.0);
    out->curves.push_back(std::move(c));
  }
  for (const Curve& c : out->curves) curves.push_back(&c);
  const auto top = analyse(curves, View4{}, error);
  if (!top) return nullptr;
  out->crossings = static_cast<uint32_t>(top->crossings.size());
  // Fit [-1, 1]^2 keeping the aspect.
  glm::dvec2 lo(1e300), hi(-1e300);
  for (const Curve& c : out->curves)
    for (const auto& p : c.positions) lo = glm::min(lo, glm::dvec2(p)), hi = glm::max(hi, glm::dvec2(p));
  const glm::dvec2 mid = 0.5 * (lo + hi);
  const double half = std::max(0.5 * std::max(hi.x - lo.x, hi.y - lo.y), 1e-9);
  // Under-passages per component as positions along it (segment + t), and the gap each side
  // in points: a few percent of the curve, at least one point.
  std::vector<std::vector<double>> under(out->curves.size());
  for (const Crossing& x : top->crossings) under[x.under_component].push_back(x.under_segment + x.under_t);
  // Each strand is one arc: its colour is that of the segment at its middle point.
  const KnotColourings colourings = knot_colourings(*top);
  const FoxColourings* paint = colourings.to_paint();
  bool coloured = paint != nullptr;
  std::vector<size_t> strand_component, strand_middle;
  for (size_t k = 0; k < out->curves.size(); ++k) {
    const auto& p = out->curves[k].positions;
    const double m = static_cast<double>(p.size());
    const double gap = std::max(1.0, 0.012 * m);
    auto hidden = [&](size_t i) {
      for (double u : under[k]) {
        double dist = std::abs(static_cast<double>(i) - u);
        dist = std::min(dist, m - dist);
        if (dist < gap) return true;
      }
      return false;
    };
    // Start the runs at a shown point so no run wraps around point 0 split in two.
    size_t start = 0;
    while (start < p.size() && hidden(start)) ++start;
    if (start == p.size()) continue;
    std::vector<glm::dvec2> run;
    for (size_t j = 0; j <= p.size(); ++j) {
      const size_t i = (start + j) % p.size();
      if (hidden(i) && j < p.size()) {
        if (run.size() > 1) {
          out->strands.push_back(run);
          strand_component.push_back(k), strand_middle.push_back((i + p.size() - run.size() / 2) % p.size());
        }
        run.clear();
        continue;
      }
      run.push_back((glm::dvec2(p[i]) - mid) / half);
    }
    if (run.size() > 1) {
      out->strands.push_back(run);
      strand_component.push_back(k), strand_middle.push_back((start + p.size() - run.size() / 2) % p.size());
    }
  }
  std::vector<std::vector<uint32_t>> arcs(out->curves.size());
  for (size_t k = 0; k < out->curves.size() && coloured; ++k) {
    arcs[k] = segment_arcs(*top, colourings.arcs, uint32_t(k), out->curves[k].positions.size());
    coloured = arcs[k].size() == out->curves[k].positions.size();
  }
  for (size_t s = 0; s < out->strands.size() && coloured; ++s)
    out->strand_colours.push_back(fox_colour(paint->example[arcs[strand_component[s]][strand_middle[s]]], paint->n));
  return out;
}

}  // namespace

std::shared_ptr<const DiagramDrawing> draw_diagram(const std::string& pd_text, std::string* error) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const DiagramDrawing>> kept;
  {
    std::lock_guard lock(mutex);
    if (auto it = kept.find(pd_text); it != kept.end()) return it->second;
  }
  std::string why;
  auto d = make_drawing(pd_text, &why);
  if (!d) {
    if (error) *error = "cannot draw the diagram " + pd_text + ": " + why;
    return nullptr;
  }
  std::lock_guard lock(mutex);
  if (kept.size() > 64) kept.clear();  // a long session's drags: keep the memory bounded
  return kept[pd_text] = d;
}

}  // namespace sb::core::knots
