// Surfaces: two-sided Phong-ish lighting with a headlight and a key light, plus the
// render modes that act per fragment (shade.glsl is prepended).
in vec3 v_pos_eye;
in vec3 v_normal_eye;
in float v_w;
in vec3 v_bary;         // barycentric coordinates (expanded draws; 1/3 each otherwise)
in vec3 v_marks_pos;    // shadow position under the crossing marks' view [su]

uniform vec4 u_colour;        // base colour, rgba
uniform int u_unlit;          // 1: u_colour as is (floor shadow, vertex dots)
uniform int u_screen_door;    // 1: cut the hole of Table 1
uniform float u_sd_t;         // hole corners m + t (v - m): inside iff min(bary) > (1 - t) / 3
uniform int u_wire;           // 1: darken facet edges
uniform float u_wire_px;
uniform int u_tunnel;         // 1: fade sheets between the eye and the probe
uniform vec3 u_probe_eye;     // the probe in camera space
uniform vec2 u_tunnel_rs;     // radius [su], softness (fraction of the radius)
uniform int u_tunnel_blend;   // 1: fade by alpha (transparent mode), 0: by screen door

// Crossing marks / cutaway (thesis 5.1.3.1, Figure 5.6), per fragment on top of the other
// modes: the exact shadow distance to the self-intersection segments this triangle lies
// near (ranges per triangle from the CPU, render/crossing_marks.h, by gl_PrimitiveID).
uniform int u_cm_mode;               // bit 0 marks, bit 1 cutaway; 0 for this item: none
uniform isamplerBuffer u_cm_marks;   // #F: (near_lo, near_hi, far_lo, far_hi), -1 = none
uniform samplerBuffer u_cm_segments; // 2 per segment: a.xyz, b.xyz [su]
uniform float u_cm_width, u_cm_cut_width;  // [su]
uniform vec3 u_cm_near_colour, u_cm_far_colour;

// The colouring mode: each triangle's sheet colour in a non-trivial Fox colouring (by
// gl_PrimitiveID). With depth colour on, the two alternate in diagonal stripes so both read.
uniform int u_sheet_colours_on;
uniform samplerBuffer u_sheet_colours;

out vec4 frag_colour;

const int CM_MAX_SEGMENTS = 4096;  // per range: a wrapped closed-curve range stays bounded

float cm_distance(vec3 p, int lo, int hi) {
  float d = 1e30;
  if (lo < 0) return d;
  int n = min(hi - lo + 1, CM_MAX_SEGMENTS);
  for (int i = 0; i < n; ++i) {
    vec3 a = texelFetch(u_cm_segments, 2 * (lo + i)).xyz;
    vec3 b = texelFetch(u_cm_segments, 2 * (lo + i) + 1).xyz;
    vec3 ab = b - a;
    float l2 = dot(ab, ab);
    float t = l2 > 0.0 ? clamp(dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
    d = min(d, length(p - (a + t * ab)));
  }
  return d;
}

void main() {
  peel_test();
  if (u_screen_door != 0 && min(v_bary.x, min(v_bary.y, v_bary.z)) > (1.0 - u_sd_t) / 3.0) discard;
  int cm_band = 0;  // 1 near sheet, 2 far sheet
  if (u_cm_mode != 0) {
    ivec4 m = texelFetch(u_cm_marks, gl_PrimitiveID);
    float d_far = cm_distance(v_marks_pos, m.z, m.w);
    if ((u_cm_mode & 2) != 0 && d_far < u_cm_cut_width) discard;  // the farther sheet cut away
    if ((u_cm_mode & 1) != 0) {
      if (d_far < u_cm_width) cm_band = 2;
      else if (cm_distance(v_marks_pos, m.x, m.y) < u_cm_width) cm_band = 1;
    }
  }
  float alpha = u_alpha;
  if (u_tunnel != 0) {
    // Distance from the eye-probe line, for fragments nearer than the probe (4.5.3).
    float len = length(u_probe_eye);
    vec3 dir = len > 0.0 ? u_probe_eye / len : vec3(0.0, 0.0, -1.0);
    float along = dot(v_pos_eye, dir);
    float off = length(v_pos_eye - dir * along);
    float r = u_tunnel_rs.x;
    float fade = along < len - 0.02 * r ? smoothstep(r * (1.0 - u_tunnel_rs.y), r, off) : 1.0;
    if (u_tunnel_blend != 0) alpha *= fade;
    else if (fade < bayer4(gl_FragCoord.xy)) discard;
  }
  if (u_unlit != 0) {
    frag_colour = vec4(u_colour.rgb, u_colour.a * alpha);
    return;
  }
  vec3 n = v_normal_eye;
  // Degenerate tangents (a pinch point, missing data): fall back to the facet normal.
  if (dot(n, n) < 1e-20) n = cross(dFdx(v_pos_eye), dFdy(v_pos_eye));
  n = normalize(n);
  vec3 to_eye = normalize(-v_pos_eye);
  if (dot(n, to_eye) < 0.0) n = -n;  // two-sided: light the side we see

  vec3 base = base_colour(u_colour.rgb, v_w);
  if (u_sheet_colours_on != 0) {
    vec3 sheet = texelFetch(u_sheet_colours, gl_PrimitiveID).rgb;
    bool stripe = u_depth_colour != 0 && mod(floor((gl_FragCoord.x + gl_FragCoord.y) / 3.0), 2.0) > 0.5;
    if (!stripe) base = sheet;
  }
  if (cm_band == 1) base = u_cm_near_colour;
  else if (cm_band == 2) base = u_cm_far_colour;
  vec3 key = normalize(vec3(0.4, 0.7, 0.6));
  float diffuse = 0.55 * max(dot(n, to_eye), 0.0) + 0.35 * max(dot(n, key), 0.0);
  float spec = pow(max(dot(n, normalize(key + to_eye)), 0.0), 32.0);
  vec3 c = base * (0.18 + diffuse) + vec3(0.25 * spec);
  if (u_wire != 0) {
    vec3 d = fwidth(v_bary);
    vec3 px = v_bary / max(d, vec3(1e-6));
    float e = min(px.x, min(px.y, px.z));
    c = mix(vec3(0.05), c, smoothstep(u_wire_px - 0.5, u_wire_px + 0.5, e));
  }
  frag_colour = vec4(c, alpha);
}
