// osmesa_floor.cpp — the floor for "render + read-back": the least a program can do to draw
// partsim's particles with OSMesa. No partsim code: an OSMesa 3.3-core context on a 1x1
// buffer, a 4x multisampled FBO (RGBA8 + depth24), the same sphere-impostor point-sprite
// shaders (read from shaders/sphere.{vert,frag}.glsl), the same uniforms, alpha-to-coverage,
// one glDrawArrays(GL_POINTS), a blit resolve into a single-sample FBO and glReadPixels RGBA.
// Per frame it uploads the particle arrays (a simulation changes them every frame), like
// partsim does.
//
//   osmesa_floor [particles=100000] [width=1280] [height=720] [frames=15] [--phases]
//                [--dump out.rgba]
// prints the median milliseconds per frame (render + resolve + read-back). --phases adds a
// glFinish after the draw and after the resolve and reports each phase's median as well
// (the extra syncs cost a little). --dump writes the last frame's RGBA rows (bottom row
// first, as GL returns them).
#include <GL/osmesa.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <glm/glm.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "render_workload.h"

#ifndef PARTSIM_SHADER_DIR
#error "PARTSIM_SHADER_DIR must name the shaders/ folder"
#endif

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

[[noreturn]] void die(const std::string& what) {
  std::fprintf(stderr, "osmesa_floor: %s\n", what.c_str());
  std::exit(1);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) die("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

GLuint compile(GLenum type, const std::string& source) {
  const GLuint s = glCreateShader(type);
  const char* text = source.c_str();
  glShaderSource(s, 1, &text, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    die(std::string("shader compile failed: ") + log);
  }
  return s;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> pos;
  bool phases = false;
  std::string dump;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--phases") {
      phases = true;
    } else if (a == "--dump" && i + 1 < argc) {
      dump = argv[++i];
    } else {
      pos.push_back(a);
    }
  }
  const std::size_t n = pos.size() > 0 ? std::stoul(pos[0]) : 100000;
  const int w = pos.size() > 1 ? std::stoi(pos[1]) : 1280;
  const int h = pos.size() > 2 ? std::stoi(pos[2]) : 720;
  const int frames = pos.size() > 3 ? std::stoi(pos[3]) : 15;

  // The same glibc setting partsim makes (PLATFORM.md): keep llvmpipe's scratch memory.
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_ACCUM_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
  OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!ctx) die("OSMesaCreateContextAttribs failed");
  unsigned char one[4] = {};
  if (!OSMesaMakeCurrent(ctx, one, GL_UNSIGNED_BYTE, 1, 1)) die("OSMesaMakeCurrent failed");

  // FBOs: 4x MSAA draw target, single-sample resolve target.
  auto renderbuffer = [&](GLenum format, int samples) {
    GLuint rb = 0;
    glGenRenderbuffers(1, &rb);
    glBindRenderbuffer(GL_RENDERBUFFER, rb);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, w, h);
    return rb;
  };
  GLuint msaa = 0, resolve = 0;
  glGenFramebuffers(1, &msaa);
  glBindFramebuffer(GL_FRAMEBUFFER, msaa);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                            renderbuffer(GL_RGBA8, 4));
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                            renderbuffer(GL_DEPTH_COMPONENT24, 4));
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) die("MSAA FBO");
  glGenFramebuffers(1, &resolve);
  glBindFramebuffer(GL_FRAMEBUFFER, resolve);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                            renderbuffer(GL_RGBA8, 0));
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) die("resolve FBO");

  // The particle shaders, exactly as shipped.
  const std::string dir = PARTSIM_SHADER_DIR;
  const GLuint prog = glCreateProgram();
  glAttachShader(prog, compile(GL_VERTEX_SHADER, readFile(dir + "/sphere.vert.glsl")));
  glAttachShader(prog, compile(GL_FRAGMENT_SHADER, readFile(dir + "/sphere.frag.glsl")));
  glLinkProgram(prog);
  GLint linked = 0;
  glGetProgramiv(prog, GL_LINK_STATUS, &linked);
  if (!linked) die("link failed");

  using namespace benchwork;
  const glm::mat4 view =
      glm::lookAt(glm::vec3(kEye[0], kEye[1], kEye[2]),
                  glm::vec3(kTarget[0], kTarget[1], kTarget[2]), glm::vec3(kUp[0], kUp[1], kUp[2]));
  const glm::mat4 proj = glm::perspective(glm::radians(kFovDeg), float(w) / float(h), kNear, kFar);
  const glm::vec3 light = glm::normalize(
      glm::mat3(view) * glm::normalize(glm::vec3(kLightDir[0], kLightDir[1], kLightDir[2])));
  const glm::vec3 up = glm::normalize(glm::mat3(view) * glm::vec3(0, 1, 0));
  GLfloat range[2] = {1, 1};
  glGetFloatv(GL_POINT_SIZE_RANGE, range);
  glUseProgram(prog);
  glUniformMatrix4fv(glGetUniformLocation(prog, "u_view"), 1, GL_FALSE, &view[0][0]);
  glUniform2f(glGetUniformLocation(prog, "u_projScale"), proj[0][0], proj[1][1]);
  glUniform2f(glGetUniformLocation(prog, "u_viewport"), float(w), float(h));
  glUniform2f(glGetUniformLocation(prog, "u_clipRange"), kNear, kFar);
  glUniform1f(glGetUniformLocation(prog, "u_maxPointSize"), range[1]);
  glUniform2f(glGetUniformLocation(prog, "u_depthCoeffs"), proj[2][2], proj[3][2]);
  glUniform3f(glGetUniformLocation(prog, "u_lightEye"), light.x, light.y, light.z);
  glUniform3f(glGetUniformLocation(prog, "u_upEye"), up.x, up.y, up.z);
  glUniform1f(glGetUniformLocation(prog, "u_aaWidth"), 0.5f);

  const Cloud cloud = makeCloud(n);
  GLuint vao = 0, vbo[3] = {};
  glGenVertexArrays(1, &vao);
  glBindVertexArray(vao);
  glGenBuffers(3, vbo);
  const float* data[3] = {cloud.positions.data(), cloud.colors.data(), cloud.radii.data()};
  const GLint comps[3] = {3, 3, 1};
  for (GLuint i = 0; i < 3; ++i) {
    glBindBuffer(GL_ARRAY_BUFFER, vbo[i]);
    glEnableVertexAttribArray(i);
    glVertexAttribPointer(i, comps[i], GL_FLOAT, GL_FALSE, 0, nullptr);
  }

  std::vector<unsigned char> pixels(static_cast<std::size_t>(w) * h * 4);
  std::vector<double> total, tDraw, tResolve, tRead;
  for (int f = 0; f < frames + 2; ++f) {  // 2 warm-up frames
    const auto t0 = Clock::now();
    glBindFramebuffer(GL_FRAMEBUFFER, msaa);
    glViewport(0, 0, w, h);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glClearColor(kBackground[0], kBackground[1], kBackground[2], 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_FALSE);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_PROGRAM_POINT_SIZE);
    glEnable(GL_SAMPLE_ALPHA_TO_COVERAGE);
    for (int i = 0; i < 3; ++i) {
      glBindBuffer(GL_ARRAY_BUFFER, vbo[i]);
      glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(cloud.radii.size() * sizeof(float) * comps[i]),
                   data[i], GL_STREAM_DRAW);
    }
    glDrawArrays(GL_POINTS, 0, GLsizei(n));
    if (phases) glFinish();
    const auto t1 = Clock::now();
    glBindFramebuffer(GL_READ_FRAMEBUFFER, msaa);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolve);
    glBlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    if (phases) glFinish();
    const auto t2 = Clock::now();
    glBindFramebuffer(GL_READ_FRAMEBUFFER, resolve);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
    const auto t3 = Clock::now();
    if (f < 2) continue;
    total.push_back(msSince(t0));
    tDraw.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    tResolve.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    tRead.push_back(std::chrono::duration<double, std::milli>(t3 - t2).count());
  }
  if (glGetError() != GL_NO_ERROR) die("a GL error occurred");
  std::printf("osmesa_floor particles=%zu size=%dx%d msaa=4 frames=%d median_ms=%.3f", n, w, h,
              frames, median(total));
  if (phases)
    std::printf(" draw_ms=%.3f resolve_ms=%.3f readpixels_ms=%.3f", median(tDraw), median(tResolve),
                median(tRead));
  std::printf("\n");
  if (!dump.empty()) {
    std::ofstream out(dump, std::ios::binary);
    out.write(reinterpret_cast<const char*>(pixels.data()), std::streamsize(pixels.size()));
  }
  OSMesaDestroyContext(ctx);
  return 0;
}
