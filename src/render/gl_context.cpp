// gl_context.cpp — backend-independent part of GLContext (the backends are separate files).
#include "render/gl_context.h"

namespace partsim {

GLContext::~GLContext() = default;

}  // namespace partsim
