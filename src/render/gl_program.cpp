// gl_program.cpp — shader compile/link with readable errors, and GL error checks.
#include "render/gl_program.h"

#include <utility>
#include <vector>

#include "core/error.h"
#include "render/shader_sources.h"

namespace partsim {
namespace {

// Inserts "#define" lines after the #version line (which must stay first), then a #line
// directive so the driver's line numbers still match the file.
std::string withDefines(const ShaderStage& stage) {
  std::string src(stage.source);
  if (stage.defines.empty()) return src;
  std::string block;
  std::size_t from = 0;
  while (from <= stage.defines.size()) {
    auto to = stage.defines.find('\n', from);
    if (to == std::string::npos) to = stage.defines.size();
    if (to > from) block += "#define " + stage.defines.substr(from, to - from) + "\n";
    from = to + 1;
  }
  std::size_t insertAt = 0;
  int versionLine = 0;  // 0-based line of the #version directive
  if (const auto v = src.find("#version"); v != std::string::npos) {
    for (std::size_t i = 0; i < v; ++i) versionLine += src[i] == '\n';
    const auto eol = src.find('\n', v);
    insertAt = eol == std::string::npos ? src.size() : eol + 1;
    if (eol == std::string::npos) block = "\n" + block;
  }
  block += "#line " + std::to_string(versionLine + 2) + "\n";
  src.insert(insertAt, block);
  return src;
}

std::string shaderLog(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::vector<char> log(static_cast<std::size_t>(length > 1 ? length : 1), '\0');
  glGetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
  std::string s(log.data());
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s.empty() ? "(the driver gave no log)" : s;
}

std::string programLog(GLuint program) {
  GLint length = 0;
  glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
  std::vector<char> log(static_cast<std::size_t>(length > 1 ? length : 1), '\0');
  glGetProgramInfoLog(program, static_cast<GLsizei>(log.size()), nullptr, log.data());
  std::string s(log.data());
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s.empty() ? "(the driver gave no log)" : s;
}

std::string describeStage(const ShaderStage& stage) {
  return stage.defines.empty() ? stage.name : stage.name + " (defines: " + stage.defines + ")";
}

}  // namespace

GLuint compileShader(GLenum type, const ShaderStage& stage) {
  const std::string src = withDefines(stage);
  const GLuint shader = glCreateShader(type);
  if (shader == 0) {
    throw RunError("glCreateShader failed for " + describeStage(stage) + " (" +
                   glEnumName(glGetError()) + ")");
  }
  const char* text = src.c_str();
  const auto length = static_cast<GLint>(src.size());
  glShaderSource(shader, 1, &text, &length);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE) {
    const std::string log = shaderLog(shader);
    glDeleteShader(shader);
    throw RunError("compiling shader " + describeStage(stage) + " failed:\n" + log);
  }
  return shader;
}

GLProgram::GLProgram(const ShaderStage& vertex, const ShaderStage& fragment)
    : name_(describeStage(vertex) + " + " + describeStage(fragment)) {
  std::vector<GLuint> shaders;
  try {
    shaders.push_back(compileShader(GL_VERTEX_SHADER, vertex));
    shaders.push_back(compileShader(GL_FRAGMENT_SHADER, fragment));
  } catch (...) {
    for (GLuint s : shaders) glDeleteShader(s);
    throw;
  }
  link(shaders);
}

GLProgram::GLProgram(const ShaderStage& vertex, const ShaderStage& geometry,
                     const ShaderStage& fragment)
    : name_(describeStage(vertex) + " + " + describeStage(geometry) + " + " +
            describeStage(fragment)) {
  std::vector<GLuint> shaders;
  try {
    shaders.push_back(compileShader(GL_VERTEX_SHADER, vertex));
    shaders.push_back(compileShader(GL_GEOMETRY_SHADER, geometry));
    shaders.push_back(compileShader(GL_FRAGMENT_SHADER, fragment));
  } catch (...) {
    for (GLuint s : shaders) glDeleteShader(s);
    throw;
  }
  link(shaders);
}

void GLProgram::link(const std::vector<GLuint>& shaders) {
  id_ = glCreateProgram();
  for (GLuint s : shaders) glAttachShader(id_, s);
  glLinkProgram(id_);
  for (GLuint s : shaders) {
    glDetachShader(id_, s);
    glDeleteShader(s);
  }
  GLint ok = GL_FALSE;
  glGetProgramiv(id_, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) {
    const std::string log = programLog(id_);
    glDeleteProgram(id_);
    id_ = 0;
    throw RunError("linking shader program " + name_ + " failed:\n" + log);
  }
  checkGLError(("building shader program " + name_).c_str());
}

GLProgram GLProgram::fromFiles(const std::string& vertexFile, const std::string& fragmentFile,
                               const std::string& defines) {
  return GLProgram(ShaderStage{vertexFile, shaderSource(vertexFile), defines},
                   ShaderStage{fragmentFile, shaderSource(fragmentFile), defines});
}

GLProgram GLProgram::fromFiles(const std::string& vertexFile, const std::string& geometryFile,
                               const std::string& fragmentFile, const std::string& defines) {
  return GLProgram(ShaderStage{vertexFile, shaderSource(vertexFile), defines},
                   ShaderStage{geometryFile, shaderSource(geometryFile), defines},
                   ShaderStage{fragmentFile, shaderSource(fragmentFile), defines});
}

GLProgram::~GLProgram() {
  if (id_ != 0) glDeleteProgram(id_);
}

GLProgram::GLProgram(GLProgram&& other) noexcept
    : id_(std::exchange(other.id_, 0)), name_(std::move(other.name_)) {}

GLProgram& GLProgram::operator=(GLProgram&& other) noexcept {
  if (this != &other) {
    if (id_ != 0) glDeleteProgram(id_);
    id_ = std::exchange(other.id_, 0);
    name_ = std::move(other.name_);
  }
  return *this;
}

GLint GLProgram::uniform(const char* uniformName) const {
  const GLint location = glGetUniformLocation(id_, uniformName);
  if (location < 0) {
    throw RunError(std::string("shader program ") + name_ + " has no active uniform '" +
                   uniformName + "'");
  }
  return location;
}

std::string glEnumName(GLenum code) {
  switch (code) {
    case GL_NO_ERROR:
      return "GL_NO_ERROR";
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    case GL_STACK_UNDERFLOW:
      return "GL_STACK_UNDERFLOW";
    case GL_STACK_OVERFLOW:
      return "GL_STACK_OVERFLOW";
    case GL_FRAMEBUFFER_COMPLETE:
      return "GL_FRAMEBUFFER_COMPLETE";
    case GL_FRAMEBUFFER_UNDEFINED:
      return "GL_FRAMEBUFFER_UNDEFINED";
    case GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT:
      return "GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT:
      return "GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_DRAW_BUFFER:
      return "GL_FRAMEBUFFER_INCOMPLETE_DRAW_BUFFER";
    case GL_FRAMEBUFFER_INCOMPLETE_READ_BUFFER:
      return "GL_FRAMEBUFFER_INCOMPLETE_READ_BUFFER";
    case GL_FRAMEBUFFER_UNSUPPORTED:
      return "GL_FRAMEBUFFER_UNSUPPORTED";
    case GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE:
      return "GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE";
    case GL_FRAMEBUFFER_INCOMPLETE_LAYER_TARGETS:
      return "GL_FRAMEBUFFER_INCOMPLETE_LAYER_TARGETS";
    default:
      break;
  }
  static const char* hex = "0123456789abcdef";
  std::string s = "0x";
  for (int shift = 12; shift >= 0; shift -= 4) s += hex[(code >> shift) & 0xfu];
  return s;
}

void checkGLError(const char* where) {
  GLenum error = glGetError();
  if (error == GL_NO_ERROR) return;
  std::string names;
  for (int i = 0; error != GL_NO_ERROR && i < 16; ++i, error = glGetError()) {
    names += (names.empty() ? "" : ", ") + glEnumName(error);
  }
  throw RunError("OpenGL error " + names + " in " + where);
}

}  // namespace partsim
