#version 330 core
// Shared prelude of the vertex shaders: the 4D -> 3D shadow projection, done on the GPU
// so a 4D rotation changes uniforms only. Prepended to surface.vert and curve.vert.

uniform mat4 u_rot4;         // SO(4), column vectors: q = R p
uniform int u_perspective;   // 0 orthographic, 1 perspective from the 4D eye at w = d
uniform float u_eye_d;       // d [su]
uniform mat4 u_view3;        // shadow space -> 3D camera (rigid)
uniform mat4 u_proj3;        // 3D camera -> clip
uniform int u_depth_z;       // 1: the depth colour follows z (curves lying in R^3), else w

// Keeps points at or behind the 4D eye finite (they are not meaningful anyway).
float eye_gap(float w) { return max(u_eye_d - w, 1e-3 * u_eye_d); }

// Shadow of p (xyz) and its 4D eye depth w (the w of R p).
vec3 shadow_of(vec4 p, out float w) {
  vec4 q = u_rot4 * p;
  w = u_depth_z != 0 ? q.z : q.w;
  if (u_perspective == 0) return q.xyz;
  return q.xyz * (u_eye_d / eye_gap(q.w));  // shadow = q.xyz * d / (d - q.w)
}

// The shadow of p under another rotation r (the crossing marks' view): as shadow_of.
vec3 shadow_under(mat4 r, vec4 p) {
  vec4 q = r * p;
  if (u_perspective == 0) return q.xyz;
  return q.xyz * (u_eye_d / eye_gap(q.w));
}

// The projection's Jacobian at p applied to tangent t: exact shadow tangents.
// d/ds [q.xyz * d/(d - q.w)] = k (dq.xyz + q.xyz dq.w / (d - q.w)), k = d/(d - q.w).
vec3 shadow_tangent(vec4 p, vec4 t) {
  vec4 q = u_rot4 * p;
  vec4 dq = u_rot4 * t;
  if (u_perspective == 0) return dq.xyz;
  float g = eye_gap(q.w);
  return (u_eye_d / g) * (dq.xyz + q.xyz * (dq.w / g));
}
