#include "scene_info.h"

#include <cstdio>

#include <nlohmann/json.hpp>

#include <core/export/atomic_file.h>
#include <core/export/export.h>
#include <core/derived_data.h>
#include <core/knots/curve_embedding.h>
#include <core/knots/knot_diagram.h>
#include <core/surface_intersections.h>

#include "json_text.h"
#include "knot_census.h"

namespace sb::app {
using nlohmann::json;

namespace {

json polynomial_json(const core::knots::Polynomial& p) { return json{{"min_power", p.min_power}, {"coeffs", p.coeffs}}; }

// The census table beside the knot table's folder (assets/knots/), or the build's copy.
std::string census_for(const std::string& knot_table) {
  const size_t knots = knot_table.rfind("/knots/");
  return sb::knots::census_path(knots == std::string::npos ? std::string(".") : knot_table.substr(0, knots));
}

// A curve with points off w = const lives in R^4: its knot type there is always trivial.
bool in_r4(const SceneItem& it) {
  for (const auto& c : it.curves)
    for (const auto& p : c->positions)
      if (p.w != c->positions.front().w) return true;
  return false;
}

// Everything --info says about one item; null where a quantity does not apply.
json item_info(const SceneItem& it, size_t index, const core::View4& view, const std::string& knot_table,
               bool with_surfaces = true) {
  json j;
  j["id"] = it.object_id() + "-" + std::to_string(index + 1);
  j["object"] = it.object_id();
  size_t vertices = 0, faces = 0;
  for (const auto& s : it.surfaces) vertices += s->positions.size(), faces += s->triangles.size();
  for (const auto& c : it.curves) vertices += c->positions.size();
  j["vertices"] = vertices;
  j["faces"] = faces;
  j["components"] = it.surfaces.size() + it.curves.size();
  for (const char* k : {"crossings", "writhe", "gauss", "pd", "alexander", "jones", "name", "self_intersection_curves",
                        "embedded"})
    j[k] = nullptr;
  // Every fact below is derived_data()'s: computed once for this geometry (and view) and
  // shared with the shadow frame, the crossing marks and the next summary.
  core::DerivedData& derived = core::derived_data();
  if (!it.curves.empty()) {
    const std::shared_ptr<const core::KnotAnalysis> a = derived.knot_analysis(it.curves, view);
    if (const auto& d = a->diagram) {
      j["crossings"] = d->crossings.size();
      j["writhe"] = d->writhe;
      j["gauss"] = d->gauss.empty() ? json(nullptr) : json(d->gauss);
      j["pd"] = d->pd;
      const std::shared_ptr<const core::KnotInvariants> inv = derived.knot_invariants(it.curves, view);
      j["jones"] = polynomial_json(inv->jones);
      if (inv->alexander) j["alexander"] = polynomial_json(*inv->alexander);
      // Fox 3-, 5-, 7-colourings of the view's diagram: counts (invariants), as for surfaces.
      if (const auto k = derived.knot_colourings(it.curves, view); k && k->has_colourings()) {
        for (const core::FoxColourings& f : k->colourings) j["colourings"][std::to_string(f.n)] = f.count;
        // A curve in R^4 is unknotted: the colourings are its 3D shadow's, as is the name.
        j["colourings_summary"] = core::colourings_summary(k->colourings) + (in_r4(it) ? " (of the 3D shadow in this view)" : "");
      }
      if (const auto id = derived.knot_identity(it.curves, view, census_for(knot_table))) {
        if (!id->name.empty()) {
          j["name"] = id->name;
          j["mirror"] = id->mirror;  // the mirror image of the census diagram's chirality
          j["chirality_known"] = id->chirality_known;
          if (!id->census_name.empty()) j["census_name"] = id->census_name;
        }
        j["verdict"] = id->verdict;
        if (!id->candidates.empty()) j["candidates"] = id->candidates;
        j["homfly"] = id->homfly.empty() ? json(nullptr) : json(id->homfly);
        if (id->determinant) j["determinant"] = *id->determinant;
        if (id->signature) j["signature"] = *id->signature;  // the right trefoil's is -2
        if (!id->factors.empty()) j["factors"] = id->factors;
        if (id->volume) j["volume"] = *id->volume;
        j["simplified_crossings"] = id->simplified_crossings;
        j["simplified_pd"] = id->simplified_pd;
        if (!id->linking.empty()) j["linking_numbers"] = id->linking;
        if (!id->error.empty()) j["regina_error"] = id->error;
        // The name is of the 3D shadow in this view: every closed curve in R^4 is unknotted.
        if (in_r4(it)) j["in_r4"] = true;
      }
      j["embedded"] = true;  // a diagram read: no strands meet in the shadow, so none in R^4
      if (d->perturbed) j["note"] = d->note;
    } else {
      // No diagram in this view says nothing of the curve itself (its shadow may cross
      // itself here only, or reach the eye): whether it meets itself in R^4 is asked apart.
      std::vector<const core::Curve*> curves;
      for (const auto& c : it.curves) curves.push_back(c.get());
      j["embedded"] = !core::knots::curves_meet(curves);
      j["note"] = a->error;
    }
  }
  if (!it.surfaces.empty() && with_surfaces) {
    size_t curves = 0;
    for (const auto& s : it.surfaces) curves += derived.shadow_curves(s, view)->size();
    j["self_intersection_curves"] = curves;
    const std::shared_ptr<const core::EmbeddingCheck> e = derived.embedding(it.surfaces);  // not the view's
    j["embedded"] = e->embedded;
    if (!e->embedded && !e->problem.empty()) j["note"] = e->problem;
    // Per surface: its broken surface diagram in this view and the invariants read from it.
    json diagrams = json::array();
    for (const auto& s : it.surfaces) {
      const std::shared_ptr<const core::SurfaceDiagram> d = derived.surface_diagram(s, view);
      json o{{"closed_curves", d->closed_curves}, {"arcs", d->arcs},           {"triple_points", d->triple_points},
             {"branch_points", d->branch_points}, {"generic", d->generic},     {"sheets", d->sheets},
             {"curves", d->curves_summary()},     {"invariants", d->invariants_summary()}};
      if (!d->problem.empty()) o["problem"] = d->problem;
      for (const core::FoxColourings& f : d->colourings) o["colourings"][std::to_string(f.n)] = f.count;
      if (d->has_invariants() && d->alexander)
        o["alexander"] = json{{"min_power", d->alexander->min_power}, {"coeffs", d->alexander->coeffs}};
      diagrams.push_back(std::move(o));
    }
    j["surface_diagrams"] = std::move(diagrams);
  }
  return j;
}

std::string text_of(const json& v) { return v.is_null() ? "-" : v.is_string() ? v.get<std::string>() : json_text(v); }

std::string poly_text(const json& p, const char* var) {
  if (p.is_null()) return "-";
  core::knots::Polynomial q;
  q.min_power = p["min_power"].get<int>();
  q.coeffs = p["coeffs"].get<std::vector<long long>>();
  return core::knots::to_string(q, var);
}

}  // namespace

std::string scene_info(const SceneModel& scene, bool as_json, const std::string& knot_table) {
  json items = json::array();
  for (size_t i = 0; i < scene.items().size(); ++i) items.push_back(item_info(scene.items()[i], i, scene.view(), knot_table));
  if (as_json) return json_text(json{{"items", items}}, 2) + "\n";
  std::string out;
  for (const json& it : items) {
    out += it["id"].get<std::string>() + " (" + it["object"].get<std::string>() + ")\n";
    out += "  vertices " + text_of(it["vertices"]) + ", faces " + text_of(it["faces"]) + ", components " +
           text_of(it["components"]) + "\n";
    if (!it["crossings"].is_null()) {
      out += "  crossings " + text_of(it["crossings"]) + ", writhe " + text_of(it["writhe"]) + "\n";
      out += "  gauss " + text_of(it["gauss"]) + "\n  pd " + text_of(it["pd"]) + "\n";
      out += "  jones " + poly_text(it["jones"], "x") + "\n  alexander " + poly_text(it["alexander"], "t") + "\n";
      if (!it["homfly"].is_null()) out += "  homfly-pt " + it["homfly"].get<std::string>() + " (a, z)\n";
      if (it.contains("determinant")) {
        out += "  determinant " + text_of(it["determinant"]);
        if (it.contains("signature")) out += ", signature " + text_of(it["signature"]);
        if (it.contains("volume")) out += ", hyperbolic volume " + text_of(it["volume"]);
        out += "\n";
      }
      if (it.contains("linking_numbers")) out += "  linking numbers " + text_of(it["linking_numbers"]) + "\n";
      if (it.contains("colourings_summary")) out += "  " + it["colourings_summary"].get<std::string>() + "\n";
      if (it.contains("simplified_crossings"))
        out += "  simplified (Reidemeister moves): this " + text_of(it["crossings"]) + "-crossing view has " +
               text_of(it["simplified_crossings"]) + " crossings" +
               (it["simplified_pd"].get<std::string>().empty() ? "" : ": " + it["simplified_pd"].get<std::string>()) + "\n";
      if (it.contains("verdict")) {
        if (it.value("in_r4", false))
          out += "  the 3D shadow in this view is " + it["verdict"].get<std::string>() +
                 "; the curve itself is unknotted in R^4 (every closed curve in R^4 is)\n";
        else
          out += "  this is " + it["verdict"].get<std::string>() + "\n";
      }
    }
    if (!it["self_intersection_curves"].is_null())
      out += "  shadow self-intersection curves " + text_of(it["self_intersection_curves"]) + "\n";
    if (!it["embedded"].is_null()) out += std::string("  embedded ") + (it["embedded"].get<bool>() ? "yes" : "no") + "\n";
    if (it.contains("surface_diagrams"))
      for (const json& d : it["surface_diagrams"])
        out += "  double curves: " + d["curves"].get<std::string>() + "\n  broken surface diagram: " +
               d["invariants"].get<std::string>() + "\n";
    if (it.contains("note")) out += "  note: " + it["note"].get<std::string>() + "\n";
  }
  return out;
}

std::string item_summary(const SceneItem& item, size_t index, const core::View4& view, const std::string& knot_table,
                         bool with_surfaces) {
  const json it = item_info(item, index, view, knot_table, with_surfaces);
  std::string out;
  if (!it["crossings"].is_null()) {
    out += text_of(it["crossings"]) + " crossings, writhe " + text_of(it["writhe"]);
    if (it.contains("verdict")) {
      const bool r4 = it.value("in_r4", false);
      out += std::string(r4 ? ": its 3D shadow is " : ": this is ") + it["verdict"].get<std::string>();
      if (it.contains("simplified_crossings") && it["simplified_crossings"] != it["crossings"])
        out += " (this " + text_of(it["crossings"]) + "-crossing view simplifies to " + text_of(it["simplified_crossings"]) +
               ")";
      if (r4) out += "; unknotted in R^4, as every closed curve there";
    }
  }
  if (!it["self_intersection_curves"].is_null()) {
    out += (out.empty() ? "" : "; ") + text_of(it["self_intersection_curves"]) + " shadow self-intersection curves";
  }
  if (!it["embedded"].is_null()) out += std::string(out.empty() ? "" : "; ") + (it["embedded"].get<bool>() ? "embedded" : "NOT embedded");
  if (it.contains("note")) out += " (" + it["note"].get<std::string>() + ")";
  if (!it["jones"].is_null()) out += "\nJones " + poly_text(it["jones"], "x") + " (x = t^1/2)";
  if (!it["alexander"].is_null()) out += "\nAlexander " + poly_text(it["alexander"], "t");
  if (it.contains("homfly") && !it["homfly"].is_null()) out += "\nHOMFLY-PT " + it["homfly"].get<std::string>();
  if (it.contains("determinant")) out += "\ndeterminant " + text_of(it["determinant"]);
  if (it.contains("signature")) out += ", signature " + text_of(it["signature"]);
  if (it.contains("volume")) out += ", volume " + text_of(it["volume"]);
  if (it.contains("linking_numbers")) out += "\nlinking numbers " + text_of(it["linking_numbers"]);
  if (it.contains("colourings_summary")) out += "\n" + it["colourings_summary"].get<std::string>();
  if (it.contains("surface_diagrams"))
    for (const json& d : it["surface_diagrams"])
      out += "\n" + d["curves"].get<std::string>() + "\n" + d["invariants"].get<std::string>();
  return out;
}

std::shared_ptr<const core::knots::DiagramDrawing> item_simplified_drawing(const SceneItem& item, const core::View4& view,
                                                                           const std::string& knot_table) {
  if (item.curves.empty()) return nullptr;
  core::DerivedData& derived = core::derived_data();
  if (!derived.knot_analysis(item.curves, view)->diagram) return nullptr;
  const auto id = derived.knot_identity(item.curves, view, census_for(knot_table));
  // A few milliseconds for a prime knot's diagram; a view that simplifies to a huge one
  // (a knot beyond the census) is not drawn at interactive rates.
  if (!id || id->simplified_pd.empty() || id->simplified_crossings > 40) return nullptr;
  return core::knots::draw_diagram(id->simplified_pd, nullptr);
}

const char* export_formats() { return "4off, 4mesh, obj, stl, knot, crossings"; }

bool export_scene(const SceneModel& scene, const std::string& format, const std::string& path, std::string* error) {
  core::Geometry all;
  std::vector<const core::Curve*> curves;
  core::CurveSet curve_set;
  for (const SceneItem& it : scene.items()) {
    for (const auto& s : it.surfaces) all.surfaces.push_back(*s);
    for (const auto& c : it.curves) {
      all.curves.push_back(*c);
      curves.push_back(c.get());
      curve_set.push_back(c);
    }
  }
  if (format == "4off" || format == "4mesh") {
    if (all.surfaces.size() != 1) {
      *error = "--export " + format + " writes one surface and the scene has " + std::to_string(all.surfaces.size()) +
               "; pick one with --object";
      return false;
    }
    return format == "4off" ? core::write_4off(all.surfaces[0], path, error)
                            : core::write_4mesh(all.surfaces[0], path, error);
  }
  if (format == "obj" || format == "stl") {
    if (all.surfaces.empty()) {
      *error = "--export " + format + " writes the shadow of surfaces and the scene has none";
      return false;
    }
    return format == "obj" ? core::write_obj_shadow(all, scene.view(), path, error)
                           : core::write_stl_shadow(all, scene.view(), path, error);
  }
  if (format == "knot" || format == "crossings") {
    if (curves.empty()) {
      *error = "--export " + format + " writes curves and the scene has none";
      return false;
    }
    if (format == "knot") return core::write_knot_txt(curves, path, error);
    const std::shared_ptr<const core::KnotAnalysis> a = core::derived_data().knot_analysis(curve_set, scene.view());
    if (!a->diagram) {
      *error = a->error;
      return false;
    }
    const core::knots::KnotDiagram* d = &*a->diagram;
    json cs = json::array();
    for (const auto& c : d->crossings)
      cs.push_back({{"index", c.index}, {"sign", c.sign}, {"over_component", c.over_component},
                    {"under_component", c.under_component}, {"over_s", c.over_s}, {"under_s", c.under_s},
                    {"position", {c.position.x, c.position.y}}, {"over_z", c.over_z}, {"under_z", c.under_z}});
    json out{{"crossings", cs}, {"writhe", d->writhe}, {"gauss", d->gauss}, {"signed_gauss", d->signed_gauss},
             {"pd", d->pd}, {"perturbed", d->perturbed}, {"note", d->note}};
    return core::write_file_atomic(path, json_text(out, 2) + "\n", error);
  }
  *error = "unknown export format '" + format + "' (formats: " + export_formats() + ")";
  return false;
}

}  // namespace sb::app
