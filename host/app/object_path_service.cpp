#include "object_path_service.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <map>

#include <core/so4.h>

namespace sb::app {

namespace {

// A closed loop over the front of a surface's shadow: an ellipse in the screen plane at
// 0.6 of the shadow's half-extent about its middle, each of its points at the depth (z)
// of the front-most vertex near it, smoothed along the loop (vertex depths step from one
// vertex to the next; the hand should glide, not climb stairs).
std::vector<glm::dvec3> front_loop(const core::Surface& s, const core::View4& view) {
  std::vector<glm::dvec3> p;
  p.reserve(s.positions.size());
  glm::dvec2 lo(1e300), hi(-1e300);
  for (const auto& q : s.positions) {
    const glm::dvec3 x = core::project(view, q).position;
    if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) continue;
    p.push_back(x);
    lo = glm::min(lo, glm::dvec2(x)), hi = glm::max(hi, glm::dvec2(x));
  }
  if (p.size() < 3) return {};
  const glm::dvec2 mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  const double cell = std::max(1e-9, std::max(half.x, half.y) / 32.0);
  std::map<std::pair<long, long>, glm::dvec3> front;  // the nearest-the-eye vertex per cell
  for (const glm::dvec3& x : p) {
    const auto key = std::make_pair(long(std::floor(x.x / cell)), long(std::floor(x.y / cell)));
    auto it = front.find(key);
    if (it == front.end() || x.z > it->second.z) front[key] = x;
  }
  std::vector<glm::dvec3> loop;
  const int n = 256;
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * 3.141592653589793 * k / n;
    const glm::dvec2 at = mid + 0.6 * glm::dvec2(half.x * std::cos(a), half.y * std::sin(a));
    const long cx = long(std::floor(at.x / cell)), cy = long(std::floor(at.y / cell));
    // The front-most vertex within two cells (a vertex spacing or so): a nearer cell may
    // hold only a back sheet's vertex where the front sheet has none.
    const glm::dvec3* best = nullptr;
    for (long dx = -2; dx <= 2; ++dx)
      for (long dy = -2; dy <= 2; ++dy) {
        auto it = front.find({cx + dx, cy + dy});
        if (it != front.end() && (!best || it->second.z > best->z)) best = &it->second;
      }
    if (best) loop.push_back(glm::dvec3(at, best->z));
  }
  std::vector<glm::dvec3> smooth = loop;
  const int m = int(loop.size()), half_window = 6;
  for (int k = 0; k < m; ++k) {
    double z = 0;
    for (int j = -half_window; j <= half_window; ++j) z += loop[size_t(((k + j) % m + m) % m)].z;
    // A hair in front of the sheet: the smoothing cuts into convex parts.
    smooth[size_t(k)].z = z / (2 * half_window + 1) + 0.03 * std::max(half.x, half.y);
  }
  return smooth;
}

}  // namespace

std::vector<glm::dvec3> object_path_shadow(const SceneModel& scene, bool* closed) {
  *closed = false;
  for (const SceneItem& it : scene.items()) {
    if (!it.visible) continue;
    for (const auto& c : it.curves) {
      if (!c || c->positions.size() < 2) continue;
      std::vector<glm::dvec3> out;
      for (const auto& q : c->positions) out.push_back(core::project(scene.view(), q).position);
      *closed = c->closed;
      return out;
    }
  }
  for (const SceneItem& it : scene.items()) {
    if (!it.visible) continue;
    for (const auto& s : it.surfaces) {
      if (!s) continue;
      std::vector<glm::dvec3> loop = front_loop(*s, scene.view());
      if (loop.size() >= 3) {
        *closed = true;
        return loop;
      }
    }
  }
  return {};
}

int32_t ObjectPathService::sample_path(double spacing_m, double* xyz_m, uint32_t capacity, uint32_t* count,
                                       uint32_t* closed) noexcept {
  if (!count || !closed || !std::isfinite(spacing_m) || !(spacing_m > 0)) return SB_ERR_INVALID_ARGUMENT;
  *count = 0;
  *closed = 0;
  try {
    bool is_closed = false;
    const std::vector<glm::dvec3> shadow = object_path_shadow(scene_, &is_closed);
    if (shadow.size() < 2) return SB_ERR_UNSUPPORTED;
    // Shadow -> device: the inverse of shadow[i] = sign[i] su_per_m (device[axis[i]] -
    // centre[axis[i]]) + view centre (calibration.h).
    const haptics::Calibration& c = calibration_;
    auto to_device = [&](const glm::dvec3& s, double* out) {
      const glm::dvec3 rel = s - centre_.centre();
      for (int i = 0; i < 3; ++i) out[c.axis[i]] = c.centre_m[c.axis[i]] + rel[i] / (c.sign[i] * c.su_per_m);
    };
    // Resampled at even spacing along the polyline (in metres).
    std::vector<double> dev(shadow.size() * 3);
    for (size_t i = 0; i < shadow.size(); ++i) to_device(shadow[i], &dev[3 * i]);
    const size_t n = shadow.size(), segs = is_closed ? n : n - 1;
    std::vector<double> out;
    double carry = 0;  // distance along the path to the next sample
    for (size_t i = 0; i < segs; ++i) {
      const double* a = &dev[3 * i];
      const double* b = &dev[3 * ((i + 1) % n)];
      const double len = std::hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
      double t = carry;
      while (t < len) {
        for (int k = 0; k < 3; ++k) out.push_back(a[k] + (t / len) * (b[k] - a[k]));
        t += spacing_m;
        if (out.size() > 3u * 10000000u) return SB_ERR_INVALID_ARGUMENT;  // a spacing absurdly small
      }
      carry = t - len;
    }
    if (!is_closed) out.insert(out.end(), &dev[3 * (n - 1)], &dev[3 * (n - 1)] + 3);
    *count = uint32_t(out.size() / 3);
    *closed = is_closed ? 1u : 0u;
    if (xyz_m) std::copy(out.begin(), out.begin() + long(3 * std::min<size_t>(capacity, *count)), xyz_m);
    return SB_OK;
  } catch (const std::exception&) {
    return SB_ERR_INVALID_ARGUMENT;  // out of memory: nothing written
  }
}

}  // namespace sb::app
