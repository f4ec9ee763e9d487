// The device seam of the field: where the fields built by MakeField run (the CPU, or with the
// CUDA backend a GPU), chosen once per process. The trainer, the uncertainty module, the mesh
// stage and the viewer only see the Field interface (core/field/field.h): a CUDA field takes and
// returns host arrays there like the CPU field, keeps its parameters' host copy (ParameterBlock)
// in sync with the GPU, and so checkpoints, the optimiser and every caller are unchanged.
//
//   SetFieldDevice(ParseFieldDevice("cuda", "--device"));  // UserError if no CUDA / no GPU
//   auto field = MakeField(config);                        // now a CUDA field (hash grid)
//
// With PLANTNERF_CUDA off (or no GPU), only FieldDevice::kCpu can be selected and nothing else
// changes. Only "HashGridField" (the fast and balanced presets) has a CUDA implementation; other
// fields stay on the CPU (with a warning) when CUDA is selected. docs/cuda.md has the status.
#pragma once

#include <memory>
#include <string>

#include "core/field/field.h"

namespace plantnerf {

// Where a field runs.
enum class FieldDevice {
  kCpu,   // the reference implementation (core/field/dual_head_field.h)
  kCuda,  // core/field/cuda/cuda_field.h (built with PLANTNERF_CUDA)
};

// "cpu" or "cuda".
std::string FieldDeviceName(FieldDevice device);

// Parses "cpu" or "cuda" (the value of `context`, e.g. "--device"); throws UserError naming the
// context, the value and what was expected otherwise. Does not check that the device is usable.
FieldDevice ParseFieldDevice(const std::string& name, const std::string& context);

// True when this binary was built with the CUDA backend (CMake PLANTNERF_CUDA).
bool CudaBackendBuilt();

// True when the CUDA backend is built in and a CUDA device can be used; `description` (may be
// null) receives the device ("NVIDIA H100 80GB HBM3, compute 9.0, 79 GiB") or why there is none.
bool CudaDeviceAvailable(std::string* description);

// The device used when none is asked for: cuda when CudaDeviceAvailable(), else cpu.
FieldDevice DefaultFieldDevice();

// Throws UserError naming `context` (e.g. "--device cuda") when `device` cannot run here: the
// build has no CUDA backend, or there is no usable CUDA device (with the driver's reason).
void RequireFieldDevice(FieldDevice device, const std::string& context);

// Selects the device on which MakeField places the fields it builds from now on (process-wide;
// default cpu). Call RequireFieldDevice first; selecting an unusable device is an InvariantError.
void SetFieldDevice(FieldDevice device);

// The device selected by SetFieldDevice (cpu unless changed).
FieldDevice CurrentFieldDevice();

// Places a freshly built field on `device`: cpu returns it unchanged; cuda wraps a hash-grid
// field (DualHeadField, otype "HashGridField") in the CUDA field and returns any other field
// unchanged after a warning (it has no CUDA kernels).
std::unique_ptr<Field> PlaceField(std::unique_ptr<Field> field, FieldDevice device);

// The device `field` runs on.
FieldDevice DeviceOf(const Field& field);

}  // namespace plantnerf
