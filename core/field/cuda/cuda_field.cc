#include "core/field/cuda/cuda_field.h"

#include <cublas_v2.h>
#include <cuda_runtime.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "core/field/cuda/field_math.h"
#include "core/field/cuda/field_params.h"
#include "core/field/cuda/kernels.h"
#include "core/util/check.h"

namespace plantnerf::cuda {
namespace {

void CudaCheck(cudaError_t error, const char* what) {
  THROW_CHECK_MSG(error == cudaSuccess, "{}: {}", what, cudaGetErrorString(error));
}
void BlasCheck(cublasStatus_t status, const char* what) {
  THROW_CHECK_MSG(status == CUBLAS_STATUS_SUCCESS, "{}: cuBLAS status {}", what,
                  static_cast<int>(status));
}
#define CUDA_CHECK(call) CudaCheck((call), #call)
#define BLAS_CHECK(call) BlasCheck((call), #call)

// A grow-only device allocation.
template <typename T>
class DeviceArray {
 public:
  DeviceArray() = default;
  DeviceArray(const DeviceArray&) = delete;
  DeviceArray& operator=(const DeviceArray&) = delete;
  ~DeviceArray() {
    if (data_ != nullptr) cudaFree(data_);
  }
  // Makes room for `count` elements (contents are lost when it grows).
  void Reserve(size_t count) {
    if (count <= capacity_) return;
    if (data_ != nullptr) CUDA_CHECK(cudaFree(data_));
    data_ = nullptr;
    capacity_ = 0;
    CUDA_CHECK(cudaMalloc(reinterpret_cast<void**>(&data_), std::max<size_t>(count, 1) * sizeof(T)));
    capacity_ = count;
  }
  void Upload(const T* src, size_t count) {
    Reserve(count);
    if (count > 0) CUDA_CHECK(cudaMemcpy(data_, src, count * sizeof(T), cudaMemcpyHostToDevice));
  }
  void Download(T* dst, size_t count) const {
    THROW_CHECK_LE(count, capacity_);
    if (count > 0) CUDA_CHECK(cudaMemcpy(dst, data_, count * sizeof(T), cudaMemcpyDeviceToHost));
  }
  void Zero(size_t count) {
    Reserve(count);
    if (count > 0) CUDA_CHECK(cudaMemset(data_, 0, count * sizeof(T)));
  }
  T* get() const { return data_; }

 private:
  T* data_ = nullptr;
  size_t capacity_ = 0;
};

// GW_l += X_lᵀ·D_l and gb_l += Σ_s D_l for every layer of an MLP with cuBLAS (field_math.h).
void AddWeightGradients(cublasHandle_t blas, const MlpParams& p, const float* input,
                        const float* hidden, const float* d, int64_t n, const float* ones,
                        float* grads) {
  const float one = 1.0f;
  math::AddWeightGradients(
      p, input, hidden, d, n, ones, grads,
      [&](bool ta, bool tb, int m, int nn, int k, const float* a, int lda, const float* b, int ldb,
          float* c, int ldc) {
        BLAS_CHECK(cublasSgemm(blas, ta ? CUBLAS_OP_T : CUBLAS_OP_N, tb ? CUBLAS_OP_T : CUBLAS_OP_N,
                               m, nn, k, &one, a, lda, b, ldb, &one, c, ldc));
      },
      [&](int m, int nn, const float* a, int lda, const float* x, float* y) {
        BLAS_CHECK(cublasSgemv(blas, CUBLAS_OP_T, m, nn, &one, a, lda, x, 1, &one, y, 1));
      });
}

AdamParams MakeAdamParams(const DeviceAdamOptions& o, double block_lr, double wd, int64_t step) {
  const double bias1 = 1.0 - std::pow(o.beta1, static_cast<double>(step));
  const double bias2 = 1.0 - std::pow(o.beta2, static_cast<double>(step));
  AdamParams u;
  u.beta1 = static_cast<float>(o.beta1);
  u.beta2 = static_cast<float>(o.beta2);
  u.one_minus_beta1 = static_cast<float>(1.0 - o.beta1);
  u.one_minus_beta2 = static_cast<float>(1.0 - o.beta2);
  u.step_size = static_cast<float>(block_lr / bias1);
  u.inv_bias2 = static_cast<float>(1.0 / bias2);
  u.epsilon = static_cast<float>(o.epsilon);
  u.l2 = o.decoupled_weight_decay ? 0.0f : static_cast<float>(wd);
  u.decoupled = o.decoupled_weight_decay ? static_cast<float>(block_lr * wd) : 0.0f;
  return u;
}

}  // namespace

bool QueryDevice(std::string* description) {
  static std::once_flag once;
  static bool usable = false;
  static std::string text;
  std::call_once(once, [] {
    int count = 0;
    const cudaError_t error = cudaGetDeviceCount(&count);
    if (error != cudaSuccess) {
      text = fmt::format("no CUDA device ({})", cudaGetErrorString(error));
      cudaGetLastError();
      return;
    }
    if (count == 0) {
      text = "no CUDA device";
      return;
    }
    cudaDeviceProp prop;
    if (cudaGetDeviceProperties(&prop, 0) != cudaSuccess) {
      text = "cudaGetDeviceProperties failed";
      cudaGetLastError();
      return;
    }
    std::string why;
    if (!ProbeKernels(&why)) {
      text = fmt::format("{} (compute {}.{}): the CUDA kernels of this build cannot run on it ({}); "
                         "rebuild with -DCMAKE_CUDA_ARCHITECTURES={}{}",
                         prop.name, prop.major, prop.minor, why, prop.major, prop.minor);
      return;
    }
    usable = true;
    text = fmt::format("{}, compute {}.{}, {:.0f} GiB", prop.name, prop.major, prop.minor,
                       static_cast<double>(prop.totalGlobalMem) / (1024.0 * 1024.0 * 1024.0));
  });
  if (description) *description = text;
  return usable;
}

// Device buffers of one Forward (and its Backward).
struct CudaHashGridField::Workspace : public FieldWorkspace {
  int64_t n = 0;
  bool has_forward = false;
  FieldParams params;
  DeviceArray<float> positions_in, directions_in, pos, enc, trunk_hidden, trunk_out, color_in,
      color_hidden, rgb_act, sigma, beta, out_rgb, trunk_d, color_d, d_enc, g_sigma, g_rgb,
      g_beta;

  // Sizes every buffer for n samples of the field described by `p`.
  void Reserve(int64_t count, const FieldParams& p) {
    const size_t m = static_cast<size_t>(count);
    const size_t E = p.trunk.input_dim, H = p.trunk.hidden_dim, O = p.trunk.output_dim;
    const size_t C = p.color.input_dim, Hc = p.color.hidden_dim;
    const size_t Lt = p.trunk.num_hidden, Lc = p.color.num_hidden;
    positions_in.Reserve(3 * m);
    directions_in.Reserve(3 * m);
    pos.Reserve(3 * m);
    enc.Reserve(E * m);
    trunk_hidden.Reserve(Lt * H * m);
    trunk_out.Reserve(O * m);
    color_in.Reserve(C * m);
    color_hidden.Reserve(Lc * Hc * m);
    rgb_act.Reserve(3 * m);
    sigma.Reserve(m);
    beta.Reserve(m);
    out_rgb.Reserve(3 * m);
    trunk_d.Reserve((Lt * H + O) * m);
    color_d.Reserve((Lc * Hc + 3) * m);
    d_enc.Reserve(E * m);
    g_sigma.Reserve(m);
    g_rgb.Reserve(3 * m);
    g_beta.Reserve(m);
  }
  // The kernels' view (inputs from positions_in / directions_in unless overridden).
  FieldBuffers Buffers() const {
    FieldBuffers b;
    b.positions = positions_in.get();
    b.directions = directions_in.get();
    b.pos = pos.get();
    b.enc = enc.get();
    b.trunk_hidden = trunk_hidden.get();
    b.trunk_out = trunk_out.get();
    b.color_in = color_in.get();
    b.color_hidden = color_hidden.get();
    b.rgb_act = rgb_act.get();
    b.sigma = sigma.get();
    b.beta = beta.get();
    b.out_rgb = out_rgb.get();
    b.trunk_d = trunk_d.get();
    b.color_d = color_d.get();
    b.d_enc = d_enc.get();
    return b;
  }
};

struct CudaHashGridField::Impl {
  mutable std::mutex mutex;
  cublasHandle_t blas = nullptr;
  FieldParams base;  // shapes and level geometry (weights and masks are set per call)
  DeviceArray<float> table, table_grads, trunk, trunk_grads, color, color_grads, ones;
  DeviceArray<uint32_t> touched_bits, rows;
  DeviceArray<float> compact;
  DeviceArray<uint64_t> trunk_pool, color_pool;
  DeviceArray<float> adam_m[3], adam_v[3];
  bool adam_ready = false;
  int64_t adam_step = 0;
  size_t ones_count = 0;
  size_t bit_words = 0;
  bool host_newer = true;     // host parameters may differ from the device: upload before use
  bool device_newer = false;  // device parameters changed (AdamStepDevice): download on demand
  std::vector<uint32_t> host_bits;
  Workspace device_ws;   // ForwardDevice / BackwardDevice
  Workspace density_ws;  // DensityAndBeta

  ~Impl() {
    if (blas != nullptr) cublasDestroy(blas);
  }
  // A device vector of n ones (bias gradients as GEMVs).
  const float* Ones(int64_t n) {
    if (static_cast<size_t>(n) > ones_count) {
      std::vector<float> host(static_cast<size_t>(n), 1.0f);
      ones.Upload(host.data(), host.size());
      ones_count = host.size();
    }
    return ones.get();
  }
};

bool CudaHashGridField::Supports(const DualHeadField& field, std::string* why) {
  return FitsKernels(field, why);
}

CudaHashGridField::CudaHashGridField(std::unique_ptr<DualHeadField> host)
    : host_(std::move(host)), impl_(std::make_unique<Impl>()) {
  THROW_CHECK(host_ != nullptr);
  std::string why;
  THROW_CHECK_MSG(Supports(*host_, &why), "{}", why);
  if (!QueryDevice(&device_description_))
    throw UserError("CUDA field", "no usable CUDA device: " + device_description_);
  BLAS_CHECK(cublasCreate(&impl_->blas));
  const DualHeadConfig& c = host_->config();
  FieldParams& p = impl_->base;
  p = MakeFieldParams(*host_);
  HashGridEncoding* grid = host_->hash_grid();
  const auto& tp = host_->trunk().mask_pool();
  const auto& cp = host_->color_mlp().mask_pool();
  THROW_CHECK(tp.empty() || c.trunk.hidden_dim <= 64);
  impl_->trunk_pool.Upload(tp.data(), tp.size());
  impl_->color_pool.Upload(cp.data(), cp.size());
  impl_->table_grads.Zero(grid->table()->values.size());
  impl_->trunk_grads.Zero(p.trunk.num_floats);
  impl_->color_grads.Zero(p.color.num_floats);
  impl_->bit_words = (p.grid.total_rows + 31) / 32;
  impl_->touched_bits.Zero(impl_->bit_words);
  UploadParametersIfStale();
}

CudaHashGridField::~CudaHashGridField() = default;

std::unique_ptr<FieldWorkspace> CudaHashGridField::MakeWorkspace() const {
  return std::make_unique<Workspace>();
}

void CudaHashGridField::UploadParametersIfStale() const {
  Impl& im = *impl_;
  if (!im.host_newer) return;
  const ParameterBlock& table = *host_->hash_grid()->table();
  im.table.Upload(table.values.data(), table.values.size());
  const auto& tv = host_->trunk().params()->values;
  im.trunk.Upload(tv.data(), tv.size());
  const auto& cv = host_->color_mlp().params()->values;
  im.color.Upload(cv.data(), cv.size());
  im.host_newer = false;
}

void CudaHashGridField::RunForward(Workspace* ws, int64_t n, const DropoutMode& dropout) const {
  Impl& im = *impl_;
  FieldParams p = im.base;
  SetPassParams(*host_, dropout, im.trunk_pool.get(), im.color_pool.get(), &p);
  FieldBuffers b = ws->Buffers();
  b.table = im.table.get();
  b.trunk_w = im.trunk.get();
  b.color_w = im.color.get();
  LaunchEncode(p.grid, b.table, b.positions, n, b.pos, b.enc);
  THROW_CHECK(LaunchFieldForward(p, b, n, false));
  CUDA_CHECK(cudaGetLastError());
  ws->params = p;
  ws->n = n;
  ws->has_forward = true;
}

void CudaHashGridField::Forward(const float* positions, const float* directions, int64_t n,
                                const DropoutMode& dropout, FieldOutput* out,
                                FieldWorkspace* base) {
  auto* ws = dynamic_cast<Workspace*>(base);
  THROW_CHECK_MSG(ws != nullptr, "workspace of another field type");
  THROW_CHECK_GE(n, 0);
  out->Resize(n);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  UploadParametersIfStale();
  ws->Reserve(n, impl_->base);
  ws->positions_in.Upload(positions, 3 * static_cast<size_t>(n));
  ws->directions_in.Upload(directions, 3 * static_cast<size_t>(n));
  RunForward(ws, n, dropout);
  ws->sigma.Download(out->sigma.data(), n);
  ws->out_rgb.Download(out->rgb.data(), 3 * n);
  ws->beta.Download(out->beta.data(), n);
}

void CudaHashGridField::RunBackward(Workspace* ws, const float* d_sigma, const float* d_rgb,
                                    const float* d_beta) {
  THROW_CHECK_MSG(ws->has_forward, "Backward() without a Forward() on this workspace");
  Impl& im = *impl_;
  const int64_t n = ws->n;
  if (n == 0) return;
  const FieldParams& p = ws->params;
  FieldBuffers b = ws->Buffers();
  b.table = im.table.get();
  b.trunk_w = im.trunk.get();
  b.color_w = im.color.get();
  LaunchFieldBackward(p, b, n, d_sigma, d_rgb, d_beta);
  CUDA_CHECK(cudaGetLastError());
  const float* ones = im.Ones(n);
  AddWeightGradients(im.blas, p.color, b.color_in, b.color_hidden, b.color_d, n, ones,
                     im.color_grads.get());
  AddWeightGradients(im.blas, p.trunk, b.enc, b.trunk_hidden, b.trunk_d, n, ones,
                     im.trunk_grads.get());
  LaunchEncodeBackward(p.grid, b.pos, b.d_enc, n, im.table_grads.get(), im.touched_bits.get());
  CUDA_CHECK(cudaGetLastError());
}

void CudaHashGridField::Backward(const float* d_sigma, const float* d_rgb, const float* d_beta,
                                 FieldWorkspace* base) {
  auto* ws = dynamic_cast<Workspace*>(base);
  THROW_CHECK_MSG(ws != nullptr, "workspace of another field type");
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const size_t n = static_cast<size_t>(ws->n);
  if (d_sigma) ws->g_sigma.Upload(d_sigma, n);
  if (d_rgb) ws->g_rgb.Upload(d_rgb, 3 * n);
  if (d_beta) ws->g_beta.Upload(d_beta, n);
  RunBackward(ws, d_sigma ? ws->g_sigma.get() : nullptr, d_rgb ? ws->g_rgb.get() : nullptr,
              d_beta ? ws->g_beta.get() : nullptr);
  DownloadGradients();
  impl_->host_newer = true;  // an optimiser step on the host blocks follows
}

void CudaHashGridField::DownloadGradients() {
  Impl& im = *impl_;
  ParameterBlock* trunk = host_->trunk().params();
  ParameterBlock* color = host_->color_mlp().params();
  im.trunk_grads.Download(trunk->grads.data(), trunk->grads.size());
  im.color_grads.Download(color->grads.data(), color->grads.size());
  // Touched rows, sorted and unique, then only their gradients.
  ParameterBlock* table = host_->hash_grid()->table();
  im.host_bits.resize(im.bit_words);
  im.touched_bits.Download(im.host_bits.data(), im.bit_words);
  table->touched_rows.clear();
  for (size_t w = 0; w < im.bit_words; ++w) {
    uint32_t word = im.host_bits[w];
    while (word) {
      table->touched_rows.push_back(static_cast<uint32_t>(w * 32 + __builtin_ctz(word)));
      word &= word - 1;
    }
  }
  const int64_t count = static_cast<int64_t>(table->touched_rows.size());
  if (count == 0) return;
  const int F = table->row_size;
  im.rows.Upload(table->touched_rows.data(), static_cast<size_t>(count));
  im.compact.Reserve(static_cast<size_t>(count) * F);
  LaunchGatherRows(im.table_grads.get(), im.rows.get(), count, F, im.compact.get());
  CUDA_CHECK(cudaGetLastError());
  std::vector<float> compact(static_cast<size_t>(count) * F);
  im.compact.Download(compact.data(), compact.size());
  float* grads = table->grads.data();
  for (int64_t i = 0; i < count; ++i) {
    const size_t row = table->touched_rows[static_cast<size_t>(i)];
    std::copy_n(compact.data() + i * F, F, grads + row * F);
  }
}

void CudaHashGridField::DensityOnly(const float* positions, int64_t n, float* sigma) const {
  DensityAndBeta(positions, n, DropoutMode::Off(), sigma, nullptr);
}

void CudaHashGridField::DensityAndBeta(const float* positions, int64_t n,
                                       const DropoutMode& dropout, float* sigma,
                                       float* beta) const {
  Impl& im = *impl_;
  std::lock_guard<std::mutex> lock(im.mutex);
  UploadParametersIfStale();
  FieldParams p = im.base;
  SetPassParams(*host_, dropout, im.trunk_pool.get(), im.color_pool.get(), &p);
  constexpr int64_t kChunk = int64_t{1} << 20;
  Workspace& ws = im.density_ws;
  for (int64_t s0 = 0; s0 < n; s0 += kChunk) {
    const int64_t m = std::min(kChunk, n - s0);
    const size_t mm = static_cast<size_t>(m);
    ws.positions_in.Upload(positions + 3 * s0, 3 * mm);
    ws.pos.Reserve(3 * mm);
    ws.enc.Reserve(static_cast<size_t>(p.trunk.input_dim) * mm);
    ws.sigma.Reserve(mm);
    ws.beta.Reserve(mm);
    FieldBuffers b;
    b.table = im.table.get();
    b.trunk_w = im.trunk.get();
    b.positions = ws.positions_in.get();
    b.pos = ws.pos.get();
    b.enc = ws.enc.get();
    b.sigma = ws.sigma.get();
    b.beta = ws.beta.get();
    LaunchEncode(p.grid, b.table, b.positions, m, b.pos, b.enc);
    THROW_CHECK(LaunchFieldForward(p, b, m, true));
    CUDA_CHECK(cudaGetLastError());
    if (sigma) ws.sigma.Download(sigma + s0, mm);
    if (beta) ws.beta.Download(beta + s0, mm);
  }
}

std::vector<ParameterBlock*> CudaHashGridField::Parameters() {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (impl_->device_newer) {
    ParameterBlock* table = host_->hash_grid()->table();
    impl_->table.Download(table->values.data(), table->values.size());
    auto& tv = host_->trunk().params()->values;
    impl_->trunk.Download(tv.data(), tv.size());
    auto& cv = host_->color_mlp().params()->values;
    impl_->color.Download(cv.data(), cv.size());
    impl_->device_newer = false;
  }
  impl_->host_newer = true;  // the caller may change the values
  return host_->Parameters();
}

void CudaHashGridField::DownloadParameters() { Parameters(); }

void CudaHashGridField::ZeroGrad() {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  host_->ZeroGrad();
  Impl& im = *impl_;
  im.trunk_grads.Zero(im.base.trunk.num_floats);
  im.color_grads.Zero(im.base.color.num_floats);
  im.table_grads.Zero(host_->hash_grid()->table()->values.size());
  im.touched_bits.Zero(im.bit_words);
}

void CudaHashGridField::ForwardDevice(const float* positions, const float* directions, int64_t n,
                                      const DropoutMode& dropout, float* sigma, float* rgb,
                                      float* beta) {
  THROW_CHECK_GE(n, 0);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  UploadParametersIfStale();
  Workspace& ws = impl_->device_ws;
  ws.Reserve(n, impl_->base);
  const size_t m = static_cast<size_t>(n);
  CUDA_CHECK(cudaMemcpyAsync(ws.positions_in.get(), positions, 3 * m * sizeof(float),
                             cudaMemcpyDeviceToDevice));
  CUDA_CHECK(cudaMemcpyAsync(ws.directions_in.get(), directions, 3 * m * sizeof(float),
                             cudaMemcpyDeviceToDevice));
  RunForward(&ws, n, dropout);
  if (sigma)
    CUDA_CHECK(cudaMemcpyAsync(sigma, ws.sigma.get(), m * sizeof(float), cudaMemcpyDeviceToDevice));
  if (rgb)
    CUDA_CHECK(cudaMemcpyAsync(rgb, ws.out_rgb.get(), 3 * m * sizeof(float),
                               cudaMemcpyDeviceToDevice));
  if (beta)
    CUDA_CHECK(cudaMemcpyAsync(beta, ws.beta.get(), m * sizeof(float), cudaMemcpyDeviceToDevice));
}

void CudaHashGridField::BackwardDevice(const float* d_sigma, const float* d_rgb,
                                       const float* d_beta) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  RunBackward(&impl_->device_ws, d_sigma, d_rgb, d_beta);
}

void CudaHashGridField::AdamStepDevice(const DeviceAdamOptions& options, double lr) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  UploadParametersIfStale();
  Impl& im = *impl_;
  ParameterBlock* blocks[3] = {host_->hash_grid()->table(), host_->trunk().params(),
                               host_->color_mlp().params()};
  float* values[3] = {im.table.get(), im.trunk.get(), im.color.get()};
  float* grads[3] = {im.table_grads.get(), im.trunk_grads.get(), im.color_grads.get()};
  if (!im.adam_ready) {
    for (int b = 0; b < 3; ++b) {
      im.adam_m[b].Zero(blocks[b]->values.size());
      im.adam_v[b].Zero(blocks[b]->values.size());
    }
    im.adam_ready = true;
  }
  ++im.adam_step;
  for (int b = 0; b < 3; ++b) {
    const ParameterBlock& block = *blocks[b];
    const double block_lr = lr * block.learning_rate_scale;
    const double wd = block.weight_decay > 0 ? block.weight_decay : options.weight_decay;
    const AdamParams u = MakeAdamParams(options, block_lr, wd, im.adam_step);
    const int64_t size = static_cast<int64_t>(block.values.size());
    if (block.sparse) {
      LaunchAdamSparse(u, values[b], grads[b], im.adam_m[b].get(), im.adam_v[b].get(),
                       im.touched_bits.get(), size / block.row_size, block.row_size);
    } else {
      LaunchAdamDense(u, values[b], grads[b], im.adam_m[b].get(), im.adam_v[b].get(), size);
    }
  }
  CUDA_CHECK(cudaGetLastError());
  im.device_newer = true;
}

void CudaHashGridField::Synchronize() const { CUDA_CHECK(cudaDeviceSynchronize()); }

}  // namespace plantnerf::cuda
