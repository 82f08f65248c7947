// Curves as screen-space ribbons with no vertex attributes: 6 vertices per segment, the
// segment's two 4D points fetched from a buffer texture by gl_VertexID, so a width in
// pixels works in a core profile (glLineWidth > 1 does not). (project4.glsl is prepended.)
uniform samplerBuffer u_points;  // #P vec4, object space [su]
uniform int u_point_count;
uniform vec2 u_viewport_px;      // framebuffer size [px]
uniform float u_width_px;
uniform int u_point_mode;        // 1: one vertex per curve point (vertex dots), GL_POINTS
uniform float u_point_px;
uniform int u_floor;             // 1: flatten onto y = u_floor_y (cast shadow)
uniform float u_floor_y;
uniform int u_seg_colours_on;       // 1: the colouring mode's colour per segment
uniform samplerBuffer u_seg_colours;  // one RGBA32F texel per segment

out float v_w;
flat out vec3 v_seg_colour;

vec4 to_clip(vec3 s) {
  if (u_floor != 0) s.y = u_floor_y;
  return u_proj3 * u_view3 * vec4(s, 1.0);
}

void main() {
  if (u_point_mode != 0) {
    float w;
    gl_Position = to_clip(shadow_of(texelFetch(u_points, gl_VertexID), w));
    gl_Position.z -= 1e-4 * gl_Position.w;
    gl_PointSize = u_point_px;
    v_w = w;
    v_seg_colour = vec3(0.0);
    return;
  }
  int seg = gl_VertexID / 6;
  int corner = gl_VertexID % 6;
  v_seg_colour = u_seg_colours_on != 0 ? texelFetch(u_seg_colours, seg).rgb : vec3(0.0);
  int ia = seg, ib = (seg + 1) % u_point_count;  // wraps for closed curves
  float wa, wb;
  vec4 ca = to_clip(shadow_of(texelFetch(u_points, ia), wa));
  vec4 cb = to_clip(shadow_of(texelFetch(u_points, ib), wb));
  // Corners 0,1,2 / 3,4,5 as two triangles: (a-, a+, b-) and (b-, a+, b+).
  bool at_b = corner == 2 || corner == 3 || corner == 5;
  float side = (corner == 1 || corner == 4 || corner == 5) ? 1.0 : -1.0;
  vec2 sa = ca.xy / max(ca.w, 1e-6) * u_viewport_px;
  vec2 sb = cb.xy / max(cb.w, 1e-6) * u_viewport_px;
  vec2 dir = sb - sa;
  dir = dot(dir, dir) > 1e-12 ? normalize(dir) : vec2(1.0, 0.0);
  vec2 offset_ndc = vec2(-dir.y, dir.x) * side * u_width_px / u_viewport_px;  // half width each side, x2 NDC
  vec4 c = at_b ? cb : ca;
  c.xy += offset_ndc * c.w;
  v_w = at_b ? wb : wa;
  gl_Position = c;
}
