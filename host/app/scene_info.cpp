#include "scene_info.h"

#include <cstdio>

#include <nlohmann/json.hpp>

#include <core/export/atomic_file.h>
#include <core/export/export.h>
#include <core/derived_data.h>
#include <core/knots/knot_diagram.h>
#include <core/surface_intersections.h>

#include "json_text.h"

namespace sb::app {
using nlohmann::json;

namespace {

json polynomial_json(const core::knots::Polynomial& p) { return json{{"min_power", p.min_power}, {"coeffs", p.coeffs}}; }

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
      if (inv->alexander) {
        j["alexander"] = polynomial_json(*inv->alexander);
        bool mirror = false;
        if (auto name = core::knots::identify(inv->jones, *inv->alexander, knot_table, &mirror)) {
          j["name"] = *name;
          j["mirror"] = mirror;  // the mirror image of the tabulated chirality
        }
      }
      j["embedded"] = true;  // analyse refuses curves whose strands meet
      if (d->perturbed) j["note"] = d->note;
    } else {
      j["embedded"] = false;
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
      if (!it["name"].is_null())
        out += "  this is " + it["name"].get<std::string>() + (it.value("mirror", false) ? " (mirror image)" : "") + "\n";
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
    if (!it["name"].is_null())
      out += ": this is " + it["name"].get<std::string>() + (it.value("mirror", false) ? " (mirror image)" : "");
    else if (it["components"].get<int>() == 1)
      out += ": not in the catalogue";
  }
  if (!it["self_intersection_curves"].is_null()) {
    out += (out.empty() ? "" : "; ") + text_of(it["self_intersection_curves"]) + " shadow self-intersection curves";
  }
  if (!it["embedded"].is_null()) out += std::string(out.empty() ? "" : "; ") + (it["embedded"].get<bool>() ? "embedded" : "NOT embedded");
  if (it.contains("note")) out += " (" + it["note"].get<std::string>() + ")";
  if (!it["jones"].is_null()) out += "\nJones " + poly_text(it["jones"], "x") + " (x = t^1/2)";
  if (!it["alexander"].is_null()) out += "\nAlexander " + poly_text(it["alexander"], "t");
  if (it.contains("surface_diagrams"))
    for (const json& d : it["surface_diagrams"])
      out += "\n" + d["curves"].get<std::string>() + "\n" + d["invariants"].get<std::string>();
  return out;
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
