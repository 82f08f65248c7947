// Curves: unlit base colour, or the depth map (shade.glsl is prepended).
// The colouring mode paints each segment its arc's colour (striped with the depth colour
// when both are on, as the surface shader does with sheets).
in float v_w;
flat in vec3 v_seg_colour;
uniform vec4 u_colour;
uniform int u_seg_colours_on;
out vec4 frag_colour;

void main() {
  peel_test();
  vec3 c = base_colour(u_colour.rgb, v_w);
  if (u_seg_colours_on != 0) {
    bool stripe = u_depth_colour != 0 && mod(floor((gl_FragCoord.x + gl_FragCoord.y) / 3.0), 2.0) > 0.5;
    if (!stripe) c = v_seg_colour;
  }
  frag_colour = vec4(c, u_colour.a);  // curves stay opaque
}
