#version 330 core
// sphere.vert.glsl — places one screen-aligned sprite over each particle's sphere.
// The sphere itself is ray-cast per pixel in sphere.frag.glsl, so the sprite only has to
// COVER the sphere's silhouette; it need not be centred on the sphere's centre. We compute
// the exact screen box of the perspective-projected sphere (tangent planes through the eye),
// clip it to the viewport and put the sprite over what is left, so off-centre spheres are
// covered fully and a sphere whose centre is just off-screen still shows its visible part.
// Default: GL_POINTS with gl_PointSize = the box's larger side (at most GL_POINT_SIZE_RANGE's
// max; bigger ones are culled here and drawn by the SPHERE_QUADS variant: instanced
// 4-vertex strips, one per particle, emitting the box's corners).
// Minimum splat (u_minSplat > 0): a sphere whose silhouette would be smaller is drawn with
// the radius that makes it u_minSplat pixels in radius at its distance (the ray-cast in
// sphere.frag.glsl then sees that sphere), so a far particle always covers a pixel instead of
// flickering between none and one as it moves across pixel centres.

layout(location = 0) in vec3 a_position;  // world, metres
layout(location = 1) in vec3 a_color;     // rgb 0..1
layout(location = 2) in float a_radius;   // world, metres

uniform mat4 u_view;
uniform vec2 u_projScale;  // (P[0][0], P[1][1]) of the symmetric perspective projection
uniform vec2 u_viewport;   // width, height in pixels
uniform vec2 u_clipRange;  // near, far (positive distances)
uniform float u_maxPointSize;
uniform float u_aaWidth;  // pixels of soft edge outside the silhouette (0 without MSAA)
uniform float u_minSplat;  // least silhouette radius in pixels (0: the true size)

flat out vec3 v_center;  // eye space
flat out float v_radius;
flat out vec3 v_color;

const vec4 kCulled = vec4(0.0, 0.0, 2.0, 1.0);  // z > w: outside the clip volume

// Slopes s = lateral/depth of the two planes through the eye tangent to a circle of radius r
// at (lateral, depth): solves (lateral - s depth)^2 = r^2 (1 + s^2). Needs depth > r.
vec2 tangentSlopes(float lateral, float depth, float r) {
  float a = depth * depth - r * r;
  float root = r * sqrt(lateral * lateral + a);
  return vec2(lateral * depth - root, lateral * depth + root) / a;
}

void main() {
  vec3 c = (u_view * vec4(a_position, 1.0)).xyz;
  float depth = -c.z;
  // Metres per pixel at the centre's distance along its ray, as sphere.frag.glsl measures it.
  float pixelMetres = length(c) * 2.0 / (u_projScale.y * u_viewport.y);
  float r = a_radius > 0.0 ? max(a_radius, u_minSplat * pixelMetres) : a_radius;
  v_center = c;
  v_radius = r;
  v_color = a_color;
  gl_PointSize = 1.0;
  // (Written so that NaN input fails the test and is culled.)
  if (!(r > 0.0 && depth + r > u_clipRange.x && depth - r < u_clipRange.y)) {
    gl_Position = kCulled;  // no radius, wholly nearer than the near plane or beyond the far one
    return;
  }
  vec2 lo = vec2(0.0);
  vec2 hi = u_viewport;  // a sphere that crosses the near plane may cover anything
  if (depth - r > u_clipRange.x) {
    vec2 sx = tangentSlopes(c.x, depth, r) * u_projScale.x;  // NDC x range
    vec2 sy = tangentSlopes(c.y, depth, r) * u_projScale.y;  // NDC y range
    lo = (vec2(sx.x, sy.x) * 0.5 + 0.5) * u_viewport;
    hi = (vec2(sx.y, sy.y) * 0.5 + 0.5) * u_viewport;
  }
  // Margin: pixel centres up to u_aaWidth outside the silhouette get antialiasing coverage,
  // and with MSAA their samples lie up to half a pixel further out. (Keep it tight: on
  // llvmpipe a sprite's cost grows with its area.)
  float margin = u_aaWidth > 0.0 ? u_aaWidth + 0.5 : 0.5;
  lo = max(lo - margin, vec2(0.0));
  hi = min(hi + margin, u_viewport);
  vec2 size = hi - lo;
  float side = max(size.x, size.y);
  if (!(size.x > 0.0 && size.y > 0.0)) {
    gl_Position = kCulled;  // off-screen
    return;
  }
#ifdef SPHERE_QUADS
  if (side <= u_maxPointSize) {
    gl_Position = kCulled;  // the GL_POINTS pass draws this one
    return;
  }
  vec2 corner = vec2(float(gl_VertexID & 1), float(gl_VertexID >> 1));
  gl_Position = vec4(mix(lo, hi, corner) / u_viewport * 2.0 - 1.0, 0.0, 1.0);
#else
  if (side > u_maxPointSize) {
    gl_Position = kCulled;  // too big for a point sprite: the SPHERE_QUADS pass draws it
    return;
  }
  gl_PointSize = side;
  gl_Position = vec4((lo + hi) / u_viewport - 1.0, 0.0, 1.0);
#endif
}
