#version 330 core
// surface.frag.glsl — a flat face lit like the meshes (hemisphere ambient + Lambert diffuse +
// a mild Blinn-Phong highlight), from the side the eye is on. With u_edges set (translucent
// faces) a line about u_edgePixels wide is drawn along the face's border, antialiased from
// the screen-space size of a metre on the face (fwidth), so a glass box shows its outline.

in vec3 v_world;
flat in vec3 v_normal;
in vec2 v_onFace;
flat in vec2 v_faceSize;
flat in vec4 v_color;

uniform vec3 u_eye;    // camera position, world
uniform vec3 u_light;  // towards the light, world, unit
uniform bool u_edges;
uniform float u_edgePixels;  // half the line width: each of the two faces at an edge draws its half

out vec4 o_color;

void main() {
  vec3 toEye = normalize(u_eye - v_world);
  vec3 n = dot(v_normal, toEye) < 0.0 ? -v_normal : v_normal;
  float ambient = mix(0.14, 0.34, 0.5 + 0.5 * n.y);
  float diffuse = max(dot(n, u_light), 0.0);
  vec3 halfway = normalize(u_light + toEye);
  float specular = diffuse > 0.0 ? 0.08 * pow(max(dot(n, halfway), 0.0), 24.0) : 0.0;
  vec3 color = v_color.rgb * (ambient + 0.7 * diffuse) + vec3(specular);
  float alpha = v_color.a;
  if (u_edges) {
    vec2 toEdge = min(v_onFace, v_faceSize - v_onFace);      // metres to the nearer edges
    vec2 pixels = toEdge / max(fwidth(v_onFace), vec2(1e-9));  // ... in pixels
    float line = clamp(u_edgePixels + 0.5 - min(pixels.x, pixels.y), 0.0, 1.0);
    color = mix(color, min(v_color.rgb * 1.2 + vec3(0.15), vec3(1.0)), line);
    alpha = mix(alpha, 0.85, line);
  }
  o_color = vec4(min(color, vec3(1.0)), alpha);
}
