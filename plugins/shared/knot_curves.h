// knot_curves: the knot catalogue shared by the `knot` and `spun_knot` plugins (and the
// `link` plugin's components). Plain data in, plain data out; no ABI types, so any
// plugin can link the static library sb_knot_curves. See docs/KNOT_CATALOGUE.md for
// where each curve comes from and how its knot type was verified.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <shadowbench/object.h>

namespace sb::knots {

// Catalogue names in Rolfsen order: "0_1", "3_1", "4_1", ..., "9_33".
std::vector<std::string> knot_names();

// The catalogue knot `name` as a smooth closed curve of `points` points in R^3 (at least
// 16, and up to 40 for the knots whose polygon through fewer samples is another knot:
// the error says how many),
// written to *xyz as x0 y0 z0 x1 y1 z1 ... (the last point does not repeat the first;
// the curve is closed). mirror negates z (the mirror image). The curve is scaled to fit
// roughly in [-1.5, 1.5]^3. Returns false and sets *error (a sentence naming the
// reason) for an unknown name or too few points; *xyz is then left empty.
bool knot_curve(const std::string& name, bool mirror, uint32_t points, std::vector<double>* xyz,
                std::string* error);

// The torus knot T(p,q) on the torus with major radius R and minor radius r (R > r > 0):
// (R + r cos(q t)) cos(p t), (R + r cos(q t)) sin(p t), -r sin(q t), t in [0, 2 pi): for
// p, q > 0 the closure of the positive braid (sigma_1 ... sigma_{p-1})^q, the chirality of
// reference.json (T(2,3) = 3_1 there); q < 0 gives the mirror image.
// p winds around the axis (z), q around the tube. At least 4 max(|p|, |q|) points (fewer
// draw another knot). Requires gcd(p,q) = 1, p >= 1 and
// q >= 1 (q = 1 or p = 1 gives the unknot); false and *error otherwise.
bool torus_knot_curve(int p, int q, double R, double r, uint32_t points, std::vector<double>* xyz,
                      std::string* error);

// Cumulative polygon arc length from point 0 (arc[0] = 0), one value per point, for a
// closed curve in R^dim given as `dim` doubles per point.
std::vector<double> arc_length(const std::vector<double>& pts, uint32_t dim);

// Emits pts (dim doubles per point) as one closed curve with its arc length; the sink
// copies everything before this returns.
int32_t add_closed_curve(sb::IGeometrySink* sink, const std::string& name, const std::vector<double>& pts,
                         uint32_t dim);

// The link catalogue ("hopf", "whitehead", "borromean", "unlink"): one closed curve per
// component (same layout as knot_curve), false and *error for an unknown name.
std::vector<std::string> link_names();
bool link_curves(const std::string& name, uint32_t points, std::vector<std::vector<double>>* components,
                 std::string* error);

}  // namespace sb::knots
