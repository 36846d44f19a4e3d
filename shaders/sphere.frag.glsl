#version 330 core
// sphere.frag.glsl — ray-casts the particle's sphere through this pixel's centre, in eye
// space: exact silhouette, surface point, normal and depth for any sphere position, so
// spheres intersect each other and the ground correctly (gl_FragDepth). Approximations:
// one ray per pixel (MSAA samples share it; the silhouette is antialiased through
// alpha-to-coverage from the ray's miss distance in pixels, which uses the on-axis pixel
// size), and a sphere cut by the near plane is shown hollow rather than capped.
// Lighting: hemisphere ambient + Lambert diffuse + a small Blinn-Phong highlight, whose
// strength and exponent a variant may override (sphere colliders are less glossy).

#ifndef SPECULAR_STRENGTH
#define SPECULAR_STRENGTH 0.28
#endif
#ifndef SHININESS
#define SHININESS 60.0
#endif

flat in vec3 v_center;
flat in float v_radius;
flat in vec3 v_color;

uniform vec2 u_projScale;    // (P[0][0], P[1][1])
uniform vec2 u_viewport;     // width, height in pixels
uniform vec2 u_clipRange;    // near, far
uniform vec2 u_depthCoeffs;  // (P[2][2], P[3][2]): ndc z = (P22 z + P32) / -z
uniform vec3 u_lightEye;     // towards the light, eye space, unit
uniform vec3 u_upEye;        // world up, eye space, unit
uniform float u_aaWidth;     // pixels of soft edge outside the silhouette (0 without MSAA)

out vec4 o_color;

void main() {
  vec2 ndc = gl_FragCoord.xy / u_viewport * 2.0 - 1.0;
  vec3 dir = normalize(vec3(ndc / u_projScale, -1.0));  // eye ray through the pixel centre
  float along = dot(dir, v_center);        // distance to the ray's closest approach
  vec3 toCenter = v_center - along * dir;  // from that point to the centre (no cancellation)
  float miss = length(toCenter);
  float pixel = along * 2.0 / (u_projScale.y * u_viewport.y);  // metres per pixel there
  float inside = (v_radius - miss) / pixel;  // pixels inside the silhouette (< 0: outside)
  if (inside < -u_aaWidth || along <= 0.0) discard;

  vec3 hit;
  vec3 n;
  if (miss < v_radius) {
    float t = along - sqrt((v_radius - miss) * (v_radius + miss));  // nearer intersection
    hit = dir * t;
    n = (hit - v_center) / v_radius;
  } else {  // antialiased fringe: shade the silhouette point nearest the ray
    n = -toCenter / max(miss, 1e-20);
    hit = v_center + n * v_radius;
  }
  if (-hit.z < u_clipRange.x) discard;  // in front of the near plane
  gl_FragDepth = 0.5 * (u_depthCoeffs.x * hit.z + u_depthCoeffs.y) / -hit.z + 0.5;

  vec3 toEye = -dir;
  float ambient = mix(0.14, 0.34, 0.5 + 0.5 * dot(n, u_upEye));
  float diffuse = max(dot(n, u_lightEye), 0.0);
  vec3 halfway = normalize(u_lightEye + toEye);
  float specular =
      diffuse > 0.0 ? SPECULAR_STRENGTH * pow(max(dot(n, halfway), 0.0), SHININESS) : 0.0;
  vec3 color = v_color * (ambient + 0.7 * diffuse) + vec3(specular);
  o_color = vec4(min(color, vec3(1.0)), clamp(inside + 0.5, 0.0, 1.0));
}
