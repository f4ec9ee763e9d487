#include "core/field/field_backend.h"

#include <atomic>

#include "core/field/dual_head_field.h"
#include "core/util/check.h"
#include "core/util/logging.h"

#ifdef PLANTNERF_HAVE_CUDA
#include "core/field/cuda/cuda_field.h"
#endif

namespace plantnerf {
namespace {

std::atomic<int> g_device{static_cast<int>(FieldDevice::kCpu)};

}  // namespace

std::string FieldDeviceName(FieldDevice device) {
  return device == FieldDevice::kCuda ? "cuda" : "cpu";
}

FieldDevice ParseFieldDevice(const std::string& name, const std::string& context) {
  if (name == "cpu") return FieldDevice::kCpu;
  if (name == "cuda") return FieldDevice::kCuda;
  throw UserError(context, "unknown device", "\"" + name + "\"", "cpu or cuda");
}

bool CudaBackendBuilt() {
#ifdef PLANTNERF_HAVE_CUDA
  return true;
#else
  return false;
#endif
}

bool CudaDeviceAvailable(std::string* description) {
#ifdef PLANTNERF_HAVE_CUDA
  return cuda::QueryDevice(description);
#else
  if (description) {
    *description = "this build has no CUDA backend (configure with -DPLANTNERF_CUDA=ON on a "
                   "machine with the CUDA toolkit)";
  }
  return false;
#endif
}

FieldDevice DefaultFieldDevice() {
  return CudaDeviceAvailable(nullptr) ? FieldDevice::kCuda : FieldDevice::kCpu;
}

void RequireFieldDevice(FieldDevice device, const std::string& context) {
  if (device == FieldDevice::kCpu) return;
  std::string why;
  if (CudaDeviceAvailable(&why)) return;
  throw UserError(context, CudaBackendBuilt() ? "no usable CUDA device: " + why : why);
}

void SetFieldDevice(FieldDevice device) {
  THROW_CHECK_MSG(device == FieldDevice::kCpu || CudaDeviceAvailable(nullptr),
                  "SetFieldDevice(cuda) without a usable CUDA device");
  g_device.store(static_cast<int>(device));
}

FieldDevice CurrentFieldDevice() { return static_cast<FieldDevice>(g_device.load()); }

std::unique_ptr<Field> PlaceField(std::unique_ptr<Field> field, FieldDevice device) {
  if (device == FieldDevice::kCpu || field == nullptr) return field;
#ifdef PLANTNERF_HAVE_CUDA
  if (dynamic_cast<cuda::CudaHashGridField*>(field.get()) != nullptr) return field;
  auto* dual = dynamic_cast<DualHeadField*>(field.get());
  std::string why;
  if (dual != nullptr && cuda::CudaHashGridField::Supports(*dual, &why)) {
    field.release();
    return std::make_unique<cuda::CudaHashGridField>(std::unique_ptr<DualHeadField>(dual));
  }
  LogWarning("the {} field stays on the CPU: {}", field->Type(),
             why.empty() ? "it has no CUDA kernels" : why);
  return field;
#else
  THROW_CHECK_MSG(false, "PlaceField(cuda) in a build without the CUDA backend");
  return field;
#endif
}

FieldDevice DeviceOf(const Field& field) {
#ifdef PLANTNERF_HAVE_CUDA
  if (dynamic_cast<const cuda::CudaHashGridField*>(&field) != nullptr) return FieldDevice::kCuda;
#endif
  (void)field;
  return FieldDevice::kCpu;
}

}  // namespace plantnerf
