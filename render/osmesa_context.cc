// OSMesa backend, loaded with dlopen (never linked: linking -lOpenGL before -lOSMesa segfaults).
#include <dlfcn.h>

#include <fmt/format.h>

#include <vector>

#include "core/util/check.h"
#include "render/context_backends.h"

namespace plantnerf::render::internal {
namespace {

// From <GL/osmesa.h> (not included: it pulls in <GL/gl.h> prototypes).
constexpr int kOsMesaFormat = 0x22;
constexpr int kOsMesaRgba = 0x1908;  // GL_RGBA
constexpr int kOsMesaDepthBits = 0x30;
constexpr int kOsMesaStencilBits = 0x31;
constexpr int kOsMesaProfile = 0x33;
constexpr int kOsMesaCoreProfile = 0x34;
constexpr int kOsMesaContextMajorVersion = 0x36;
constexpr int kOsMesaContextMinorVersion = 0x37;
constexpr unsigned kGlUnsignedByte = 0x1401;

using OSMesaContext = void*;
using CreateContextAttribsFn = OSMesaContext (*)(const int* attribs, OSMesaContext share);
using DestroyContextFn = void (*)(OSMesaContext);
using MakeCurrentFn = unsigned char (*)(OSMesaContext, void* buffer, unsigned type, int width, int height);
using GetProcAddressFn = void* (*)(const char* name);

struct OsMesaLibrary {
  void* handle = nullptr;
  CreateContextAttribsFn create = nullptr;
  DestroyContextFn destroy = nullptr;
  MakeCurrentFn make_current = nullptr;
  GetProcAddressFn get_proc = nullptr;
  std::string error;
};

const OsMesaLibrary& Library() {
  static const OsMesaLibrary lib = [] {
    OsMesaLibrary l;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so.6", "libOSMesa.so"}) {
      l.handle = dlopen(name, RTLD_NOW | RTLD_LOCAL);
      if (l.handle) break;
    }
    if (!l.handle) {
      l.error = "libOSMesa.so.8 not found (install the Debian package libosmesa6)";
      return l;
    }
    l.create = reinterpret_cast<CreateContextAttribsFn>(dlsym(l.handle, "OSMesaCreateContextAttribs"));
    l.destroy = reinterpret_cast<DestroyContextFn>(dlsym(l.handle, "OSMesaDestroyContext"));
    l.make_current = reinterpret_cast<MakeCurrentFn>(dlsym(l.handle, "OSMesaMakeCurrent"));
    l.get_proc = reinterpret_cast<GetProcAddressFn>(dlsym(l.handle, "OSMesaGetProcAddress"));
    if (!l.create || !l.destroy || !l.make_current || !l.get_proc) {
      l.error = "libOSMesa lacks OSMesaCreateContextAttribs (needs Mesa >= 11.2)";
    }
    return l;
  }();
  return lib;
}

class OsMesaContext final : public Context {
 public:
  OsMesaContext(OSMesaContext context) : context_(context), buffer_(16 * 16 * 4) {}
  ~OsMesaContext() override {
    ForgetLoadedContext(this);
    Library().destroy(context_);
  }
  Backend backend() const override { return Backend::kOsMesa; }
  void MakeCurrent() override {
    if (!Library().make_current(context_, buffer_.data(), kGlUnsignedByte, 16, 16)) {
      throw UserError("OSMesa", "OSMesaMakeCurrent failed");
    }
    LoadFunctionsIfNeeded();
  }
  void* GetProcAddress(const char* name) const override { return Library().get_proc(name); }

 private:
  OSMesaContext context_;
  std::vector<unsigned char> buffer_;  // the (unused) default framebuffer
};

}  // namespace

std::unique_ptr<Context> CreateOsMesaContext(const ContextOptions& options) {
  const OsMesaLibrary& lib = Library();
  if (!lib.error.empty()) throw UserError("OSMesa backend", lib.error);
  const int attribs[] = {kOsMesaFormat, kOsMesaRgba,
                         kOsMesaDepthBits, 24,
                         kOsMesaStencilBits, 8,
                         kOsMesaProfile, kOsMesaCoreProfile,
                         kOsMesaContextMajorVersion, options.gl_major,
                         kOsMesaContextMinorVersion, options.gl_minor,
                         0};
  OSMesaContext context = lib.create(attribs, nullptr);
  if (!context) {
    throw UserError("OSMesa backend", "cannot create a core-profile context",
                    fmt::format("{}.{}", options.gl_major, options.gl_minor), "OpenGL >= 3.3 core");
  }
  auto result = std::make_unique<OsMesaContext>(context);
  result->MakeCurrent();
  return result;
}

}  // namespace plantnerf::render::internal
