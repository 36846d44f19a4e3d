#version 330 core
// mesh.frag.glsl — two-sided lighting of a cloth-like surface with the spheres' light: a back
// face (gl_FrontFacing false; counter-clockwise = front) uses the flipped normal and the back
// colour. Hemisphere ambient + Lambert diffuse as in sphere.frag.glsl, plus a mild, broad
// Blinn-Phong highlight (cloth is not glossy). A vertex whose triangles are all degenerate has
// no smooth normal: the face normal from screen-space derivatives stands in.

in vec3 v_world;
in vec3 v_normal;

uniform vec3 u_eye;    // camera position, world
uniform vec3 u_light;  // towards the light, world, unit
uniform vec3 u_frontColor;
uniform vec3 u_backColor;

out vec4 o_color;

void main() {
  vec3 toEye = normalize(u_eye - v_world);
  vec3 n;
  vec3 albedo = gl_FrontFacing ? u_frontColor : u_backColor;
  float len = length(v_normal);
  if (len > 1e-20) {
    n = gl_FrontFacing ? v_normal / len : -v_normal / len;
  } else {
    n = normalize(cross(dFdx(v_world), dFdy(v_world)));
    if (dot(n, toEye) < 0.0) n = -n;
  }
  float ambient = mix(0.14, 0.34, 0.5 + 0.5 * n.y);
  float diffuse = max(dot(n, u_light), 0.0);
  vec3 halfway = normalize(u_light + toEye);
  float specular = diffuse > 0.0 ? 0.07 * pow(max(dot(n, halfway), 0.0), 16.0) : 0.0;
  vec3 color = albedo * (ambient + 0.7 * diffuse) + vec3(specular);
  o_color = vec4(min(color, vec3(1.0)), 1.0);
}
