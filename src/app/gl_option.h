// gl_option.h — the --gl flag (which OpenGL context backend renders), for every subcommand that
// renders: addGLOption(cmd, spec-field-or-variable); the value is then copied into each
// scene's RenderSpec::gl (Overrides::gl). An unknown name is a usage error (exit 2) naming
// the flag and the accepted names.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "core/view.h"
#include "render/gl_context.h"

namespace partsim {

inline CLI::Option* addGLOption(CLI::App* cmd, GLBackend& backend) {
  std::string list;
  for (std::string_view n : glBackendNames()) list += (list.empty() ? "" : " | ") + std::string(n);
  // Name -> the enum's number, which CLI11 then stores in `backend`.
  const CLI::Validator byName(
      [list](std::string& value) -> std::string {
        const auto b = parseGLBackend(value);
        if (!b) return "unknown backend \"" + value + "\" (expected " + list + ")";
        value = std::to_string(static_cast<int>(*b));
        return std::string();
      },
      "");
  return cmd
      ->add_option("--gl", backend,
                   "OpenGL backend: " + list +
                       " (default osmesa; egl: a GPU if EGL has one, else Mesa's surfaceless "
                       "llvmpipe)")
      ->transform(byName)
      ->type_name("BACKEND");
}

}  // namespace partsim
