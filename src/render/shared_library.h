// shared_library.h — a GL backend's library, opened with dlopen when the backend is first
// used (RTLD_LOCAL: its gl* symbols stay out of the process's global scope) and kept open until
// exit, as the driver's own state is. Usage:
//   const SharedLibrary& lib = SharedLibrary::load({"libEGL.so.1"});
//   if (!lib.ok()) ... lib.error() ...;  auto f = lib.symbol<PFNFOO>("foo");
#pragma once

#include <dlfcn.h>

#include <initializer_list>
#include <string>

namespace partsim {

class SharedLibrary {
 public:
  // Tries each name in turn; the first that opens wins. Not thread-safe by itself: callers
  // hold the result in a function-local static.
  static SharedLibrary open(std::initializer_list<const char*> names) {
    SharedLibrary lib;
    for (const char* name : names) {
      lib.handle_ = dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (lib.handle_) {
        lib.name_ = name;
        lib.error_.clear();
        return lib;
      }
      const char* why = dlerror();
      lib.error_ += (lib.error_.empty() ? "" : "; ") + std::string(why ? why : name);
    }
    return lib;
  }

  bool ok() const { return handle_ != nullptr; }
  const std::string& name() const { return name_; }    // the name that opened
  const std::string& error() const { return error_; }  // why none opened (dlerror of each)

  template <class Fn>
  Fn symbol(const char* name) const {
    return handle_ ? reinterpret_cast<Fn>(dlsym(handle_, name)) : nullptr;
  }

 private:
  void* handle_ = nullptr;  // never dlclosed
  std::string name_, error_;
};

}  // namespace partsim
