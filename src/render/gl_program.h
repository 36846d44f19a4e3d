// gl_program.h — compiles and links GLSL programs, turning every failure into a RunError
// that names the shader file and quotes the driver's log; and checkGLError() after a pass.
// Usage: GLProgram p = GLProgram::fromFiles("sphere.vert.glsl", "sphere.frag.glsl");
//        glUseProgram(p.id()); GLint loc = p.uniform("u_view"); ... checkGLError("sphere pass");
// Needs a current context (gl_context.h). Move-only; deletes its program when destroyed.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "render/gl_api.h"

namespace partsim {

// One shader stage's source: the file name (used in error messages) and its text, plus
// "#define" lines to insert right after its #version line (one name or "NAME VALUE" each).
struct ShaderStage {
  std::string name;
  std::string_view source;
  std::string defines;  // e.g. "SPHERE_QUADS" or "A 1\nB 2"; empty for none
};

class GLProgram {
 public:
  // Compiles both stages and links them; throws RunError naming the file and the driver log.
  GLProgram(const ShaderStage& vertex, const ShaderStage& fragment);
  // With a geometry stage between them (GL 3.2+).
  GLProgram(const ShaderStage& vertex, const ShaderStage& geometry, const ShaderStage& fragment);
  // Same, with the sources embedded from shaders/ (shader_sources.h).
  static GLProgram fromFiles(const std::string& vertexFile, const std::string& fragmentFile,
                             const std::string& defines = "");
  static GLProgram fromFiles(const std::string& vertexFile, const std::string& geometryFile,
                             const std::string& fragmentFile, const std::string& defines);
  ~GLProgram();
  GLProgram(GLProgram&& other) noexcept;
  GLProgram& operator=(GLProgram&& other) noexcept;
  GLProgram(const GLProgram&) = delete;
  GLProgram& operator=(const GLProgram&) = delete;

  GLuint id() const { return id_; }
  const std::string& name() const { return name_; }
  // The location of a uniform; throws RunError if the program has no active uniform by that name
  // (a typo, or the compiler removed it as unused) so a missing binding never goes unnoticed.
  GLint uniform(const char* uniformName) const;

 private:
  void link(const std::vector<GLuint>& shaders);  // links, then deletes the shaders

  GLuint id_ = 0;
  std::string name_;  // "vert.glsl + frag.glsl", for messages
};

// Compiles one stage; throws RunError "compiling <name>: <driver log>" on failure.
GLuint compileShader(GLenum type, const ShaderStage& stage);

// Throws RunError "OpenGL error GL_INVALID_OPERATION in <where>" if the GL error flag is set
// (all pending errors are drained and named).
void checkGLError(const char* where);

// The name of a GL error or framebuffer status code, e.g. "GL_INVALID_ENUM", or "0x1234".
std::string glEnumName(GLenum code);

}  // namespace partsim
