// The hash-grid field (fast / balanced presets) on a CUDA GPU (built with PLANTNERF_CUDA; see
// core/field/field_backend.h for how it is selected and docs/cuda.md for its status).
//
// It wraps a CPU DualHeadField, which stays the owner of the configuration, the dropout masks and
// the host copy of the parameters (Parameters()): checkpoints, the CPU optimiser and every caller
// of the Field interface work unchanged. Two ways to drive it:
//  - The Field interface (host arrays): each call copies its inputs to the GPU and its outputs
//    back. Host parameters are uploaded before a Forward whenever they may have changed (after
//    Parameters() was called or after a Backward, i.e. an optimiser step); Backward() downloads
//    the dense gradients and the touched rows of the table gradient, so the host blocks hold
//    exactly what the CPU field would (touched_rows sorted and unique).
//  - The device API (ForwardDevice, BackwardDevice, AdamStepDevice): arrays already on the GPU
//    and Adam on the GPU, nothing copied per step; the parameters stay on the GPU until
//    Parameters() or DownloadParameters() brings them back (bench/cuda/field_step_bench.cc).
//
// Results agree with the CPU field to float rounding (same masks, same operations; table
// gradients are summed with atomics, so their last bits depend on scheduling). Calls are
// serialised by a mutex: concurrent Forward() calls with their own workspaces (MC passes, render
// tiles) are safe and run one after another on the GPU. SetThreadPool is ignored.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "core/field/dual_head_field.h"
#include "core/field/field.h"

namespace plantnerf::cuda {

// True when a CUDA device can be used; `description` (may be null) gets its name, compute
// capability and memory, or the reason there is none (driver missing, no device, ...).
bool QueryDevice(std::string* description);

// Adam hyper-parameters of one device step (core/train/adam.h; the same update).
struct DeviceAdamOptions {
  double beta1 = 0.9;
  double beta2 = 0.99;
  double epsilon = 1e-15;
  double weight_decay = 0.0;           // λ of blocks that set none
  bool decoupled_weight_decay = true;  // AdamW form
};

class CudaHashGridField : public Field {
 public:
  // True when `field` fits the CUDA kernels: a hash grid, SH directions, no skip layers, every
  // layer ≤ 64 wide, ≤ 8 hidden layers per MLP. Otherwise false with the reason in `why`.
  static bool Supports(const DualHeadField& field, std::string* why);

  // Takes over `host` (Supports() must hold, else InvariantError) and copies its parameters to
  // the GPU. Throws UserError when the GPU cannot be used.
  explicit CudaHashGridField(std::unique_ptr<DualHeadField> host);
  ~CudaHashGridField() override;

  // Parameters: the host blocks stay the master copy between device steps.
  // The host blocks, first brought up to date from the device when it holds newer values.
  std::vector<ParameterBlock*> Parameters() override;
  // Clears the host and the device gradients.
  void ZeroGrad() override;

  // Density queries, on the GPU in chunks of 2^20 samples.
  // σ only (occupancy updates, meshing).
  void DensityOnly(const float* positions_in_unit_box, int64_t n, float* sigma) const override;
  // σ and β under `dropout` (the mesh's MC passes).
  void DensityAndBeta(const float* positions_in_unit_box, int64_t n, const DropoutMode& dropout,
                      float* sigma, float* beta) const override;

  // The training path, host arrays in and out.
  // A workspace of device buffers (inputs, activations, outputs, gradients).
  std::unique_ptr<FieldWorkspace> MakeWorkspace() const override;
  // Uploads the inputs (and the parameters when the host copy is newer), runs the fused
  // kernels, downloads σ, rgb and β.
  void Forward(const float* positions_in_unit_box, const float* directions, int64_t n,
               const DropoutMode& dropout, FieldOutput* out, FieldWorkspace* ws) override;
  // Uploads the output gradients, runs the backward kernels and downloads the parameter
  // gradients into the host blocks, where the CPU optimiser steps.
  void Backward(const float* d_sigma, const float* d_rgb, const float* d_beta,
                FieldWorkspace* ws) override;

  // Delegated to the host field.
  std::string Type() const override { return host_->Type(); }
  Json Config() const override { return host_->Config(); }
  float DropoutProbability() const override { return host_->DropoutProbability(); }
  void SetFrequencyAnnealing(float progress) override { host_->SetFrequencyAnnealing(progress); }
  void SetThreadPool(ThreadPool* pool) override { host_->SetThreadPool(pool); }
  int64_t WorkspaceBytesPerSample() const override { return host_->WorkspaceBytesPerSample(); }

  // ---- Device API: every pointer is a device pointer (cudaMalloc'd by the caller). ----

  // Forward of n samples kept on the GPU (positions n×3, directions n×3); writes σ (n), rgb
  // (n×3) and β (n) (any output may be null) and keeps the activations for BackwardDevice.
  void ForwardDevice(const float* positions, const float* directions, int64_t n,
                     const DropoutMode& dropout, float* sigma, float* rgb, float* beta);
  // Backward of the last ForwardDevice (any gradient may be null): accumulates into the device
  // gradients (cleared by ZeroGrad()).
  void BackwardDevice(const float* d_sigma, const float* d_rgb, const float* d_beta);
  // One Adam step on the GPU over the device gradients (dense blocks fully, the table lazily:
  // touched rows only), with learning rate `lr`; the moments live on the GPU.
  void AdamStepDevice(const DeviceAdamOptions& options, double lr);
  // Copies the device parameters into the host blocks (after AdamStepDevice).
  void DownloadParameters();
  // Waits for the GPU (for timing).
  void Synchronize() const;

  // The wrapped CPU field (host copy of the parameters, configuration, masks).
  DualHeadField& host() { return *host_; }
  // The device this field runs on (QueryDevice's description).
  const std::string& device_description() const { return device_description_; }

 private:
  struct Impl;
  struct Workspace;
  void UploadParametersIfStale() const;
  void RunForward(Workspace* ws, int64_t n, const DropoutMode& dropout) const;
  void RunBackward(Workspace* ws, const float* d_sigma, const float* d_rgb, const float* d_beta);
  void DownloadGradients();

  std::unique_ptr<DualHeadField> host_;
  std::unique_ptr<Impl> impl_;
  std::string device_description_;
};

}  // namespace plantnerf::cuda
