// Surfaces: 4D positions and tangents in, shadow-space lighting inputs out.
// (project4.glsl is prepended.) Two ways in: indexed attributes (the plain, fastest
// path), or "expanded": 3 vertices per triangle with no attributes, each fetched from
// the same buffers through buffer textures by gl_VertexID, so a fragment knows its
// barycentric coordinates (screen door, wireframe) with no extra geometry.
layout(location = 0) in vec4 a_pos;   // object space [su]
layout(location = 1) in vec4 a_tu;    // d/du
layout(location = 2) in vec4 a_tv;    // d/dv

uniform int u_expanded;
uniform samplerBuffer u_verts;    // 3 texels per vertex: pos, tu, tv
uniform usamplerBuffer u_indices; // 3 texels per triangle
uniform int u_floor;              // 1: flatten onto the plane y = u_floor_y (cast shadow)
uniform float u_floor_y;
uniform float u_point_px;         // gl_PointSize for vertex dots
uniform float u_depth_bias;
uniform mat4 u_cm_rot4;           // the view the crossing marks were computed for       // clip-space z pulled towards the eye (dots over faces)

out vec3 v_pos_eye;     // 3D camera space
out vec3 v_normal_eye;  // unnormalised; zero where the tangents are degenerate
out float v_w;          // 4D eye depth
out vec3 v_bary;
out vec3 v_marks_pos;   // shadow under the marks' view: bands stay put while they catch up

void main() {
  vec4 p = a_pos, tu = a_tu, tv = a_tv;
  v_bary = vec3(1.0 / 3.0);
  if (u_expanded != 0) {
    int idx = int(texelFetch(u_indices, gl_VertexID).r);
    p = texelFetch(u_verts, 3 * idx);
    tu = texelFetch(u_verts, 3 * idx + 1);
    tv = texelFetch(u_verts, 3 * idx + 2);
    int corner = gl_VertexID % 3;
    v_bary = vec3(corner == 0, corner == 1, corner == 2);
  }
  float w;
  vec3 s = shadow_of(p, w);
  v_marks_pos = shadow_under(u_cm_rot4, p);
  // The shadow's normal is the cross of the mapped tangents: exact under any rotation.
  vec3 n = cross(shadow_tangent(p, tu), shadow_tangent(p, tv));
  if (u_floor != 0) {
    s.y = u_floor_y;
    n = vec3(0.0, 1.0, 0.0);
  }
  vec4 e = u_view3 * vec4(s, 1.0);
  v_pos_eye = e.xyz;
  v_normal_eye = mat3(u_view3) * n;
  v_w = w;
  gl_Position = u_proj3 * e;
  gl_Position.z -= u_depth_bias * gl_Position.w;
  gl_PointSize = u_point_px;
}
