// gl_buffer.h — a GL buffer object refilled every frame: each upload orphans the old storage
// (a draw still in flight may read it) and fills new storage, grown by 1.5x as needed.
// Usage: StreamBuffer b; b.upload(GL_ARRAY_BUFFER, data, bytes);  // leaves b bound to target
// Needs a current context; created and deleted with it. Move-free, copy-free.
#pragma once

#include <algorithm>
#include <cstddef>

#include "render/gl_api.h"

namespace partsim {

class StreamBuffer {
 public:
  StreamBuffer() { glGenBuffers(1, &id_); }
  ~StreamBuffer() { glDeleteBuffers(1, &id_); }
  StreamBuffer(const StreamBuffer&) = delete;
  StreamBuffer& operator=(const StreamBuffer&) = delete;

  GLuint id() const { return id_; }

  // Binds the buffer to `target` and gives it fresh storage of at least `bytes` (contents
  // undefined); fill it with glBufferSubData.
  void reserve(GLenum target, std::size_t bytes) {
    glBindBuffer(target, id_);
    if (bytes > capacity_) capacity_ = std::max(bytes, capacity_ * 3 / 2);
    glBufferData(target, static_cast<GLsizeiptr>(capacity_), nullptr, GL_STREAM_DRAW);
  }

  // reserve(), then copies `bytes` from `data` to the start of the buffer.
  void upload(GLenum target, const void* data, std::size_t bytes) {
    reserve(target, bytes);
    if (bytes > 0) glBufferSubData(target, 0, static_cast<GLsizeiptr>(bytes), data);
  }

 private:
  GLuint id_ = 0;
  std::size_t capacity_ = 0;  // bytes
};

}  // namespace partsim
