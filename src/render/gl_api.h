// gl_api.h — the one include for OpenGL 3.3+ core entry points in render/.
// Every backend we use (OSMesa today, EGL/libOpenGL later) exports the gl* symbols
// directly, so prototypes are enough: no loader. Include this, never <GL/gl.h> directly.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>
