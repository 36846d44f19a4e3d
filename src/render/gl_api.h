// gl_api.h — the one include for OpenGL 3.3+ core entry points in render/. Include this, never
// <GL/gl.h> or <GL/glcorearb.h> directly.
// No GL library is linked: each backend (OSMesa, EGL; gl_context.h) hands its GetProcAddress to
// a table of every GL 1.0-4.5 core function (gl_functions.h), and `glFoo(...)` is a macro that
// calls through the table of the context made current on this thread. So libOSMesa (which
// exports gl* itself) and glvnd's libEGL/libGLdispatch never clash over gl* symbols, and a
// new GL call needs no list to be edited. Calling GL with no partsim context current on the
// thread dereferences a null table (as undefined as GL without a context).
#pragma once

#include <GL/glcorearb.h>  // types, enums and PFNGL*PROC typedefs only (no prototypes)

// <GL/gl.h> and <GL/glext.h> must not be mixed with glcorearb.h: make later includes no-ops.
#ifndef __gl_h_
#define __gl_h_ 1
#endif
#ifndef __glext_h_
#define __glext_h_ 1
#endif

#include "render/gl_functions.h"

namespace partsim::gl {

// Version: GL 3.3 is 33. The renderer needs every function up to kRequiredVersion; newer ones
// are null where the context lacks them.
inline constexpr int kRequiredVersion = 33;

struct Functions {
#define PARTSIM_GL_MEMBER(version, type, name) type name = nullptr;
  PARTSIM_GL_FUNCTIONS(PARTSIM_GL_MEMBER)
#undef PARTSIM_GL_MEMBER
};

// The table of the partsim GL context current on this thread (GLContext::makeCurrent sets it).
extern constinit thread_local const Functions* current;

}  // namespace partsim::gl

#define PARTSIM_GL_CALL(name) (::partsim::gl::current->name)
