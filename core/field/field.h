// The radiance field interface: a dual-head MC-Dropout field that maps a point in
// the unit box and a view direction to density σ, colour c (sigmoid) and aleatoric variance β.
// Two backbones implement it: HashGridField (fast / balanced presets) and NerfMlpField (paper).
//
// Contract for callers (trainer, uncertainty, mesh):
//  - Positions are in the scene's unit box [0,1]^3 (core/volume/sampling.h maps world rays into
//    it); points outside are clamped to the box. Directions are unit vectors in world axes.
//  - Forward() stores what Backward() needs in the Workspace; call Backward() with the same
//    workspace before the next Forward() on it. Backward() ACCUMULATES into the parameter grads.
//  - Forward() and the density calls only read the parameters: with no thread pool set, several
//    threads may run them at once, each with its own workspace (MC passes, tiles of a render).
//  - Outputs of Forward() are bitwise independent of the thread count (fixed 512-sample chunks).
//  - Training is deterministic for a fixed seed and thread count (fixed chunking, per-thread
//    gradient buffers reduced in a fixed order, hash-table gradients partitioned by level).
//  - Sparse ParameterBlocks (hash tables) list in `touched_rows` every row that received a
//    gradient since the last ZeroGrad(). Only listed rows hold gradients: the grads of rows not
//    listed are stale (ZeroGrad() clears the list, not the buffer; the first touch after it
//    overwrites the row), so a lazy Adam must read and update exactly the listed rows.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/util/json.h"

namespace plantnerf {

class ThreadPool;

// A flat block of trainable parameters with its gradient buffer (same size as `values`).
struct ParameterBlock {
  std::string name;           // e.g. "hash_grid.table", "density_mlp.w0"
  std::vector<float> values;  // parameters, row-major in rows of `row_size`
  std::vector<float> grads;   // dL/dvalues, accumulated by Backward()
  bool sparse = false;        // true: only the grads of `touched_rows` are meaningful
  int row_size = 1;           // floats per row (hash table: features per entry)
  std::vector<uint32_t> touched_rows;  // sparse blocks: rows touched since ZeroGrad (unique)
  float learning_rate_scale = 1.0f;    // the optimiser multiplies its learning rate by this
  float weight_decay = 0.0f;           // suggested L2 weight decay for this block (0: none)
};

// How dropout masks are drawn in a forward pass.
struct DropoutMode {
  enum class Kind {
    kOff,        // deterministic network (no dropout, no rescaling)
    kPerSample,  // training: an independent mask per sample, derived from `seed` and the index
    kFixedPass,  // MC inference: one mask for every sample of the pass ("a sampled network")
  };
  Kind kind = Kind::kOff;
  uint64_t seed = 0;  // per-sample: the step's seed; fixed pass: the pass seed

  // No dropout.
  static DropoutMode Off() { return {Kind::kOff, 0}; }
  // Training masks, one per sample, reproducible from `step_seed` and the sample index.
  static DropoutMode PerSample(uint64_t step_seed) { return {Kind::kPerSample, step_seed}; }
  // One mask for the whole pass, drawn from `pass_seed` (same seed ⇒ same network).
  static DropoutMode FixedPass(uint64_t pass_seed) { return {Kind::kFixedPass, pass_seed}; }
};

// Per-sample outputs of the field. Resize() keeps capacity, so reuse one across steps.
struct FieldOutput {
  std::vector<float> sigma;  // n, density ≥ 0 in unit-box units (per unit of t in the unit box)
  std::vector<float> rgb;    // n×3, in (0,1)
  std::vector<float> beta;   // n, aleatoric variance in [beta_min, 0.25]
  // Sizes the arrays for n samples.
  void Resize(int64_t n) {
    sigma.resize(n);
    rgb.resize(3 * n);
    beta.resize(n);
  }
};

// Opaque per-call storage of a field (activations for Backward, scratch). Make one with
// Field::MakeWorkspace() and reuse it across steps: it grows and never shrinks.
class FieldWorkspace {
 public:
  virtual ~FieldWorkspace() = default;
};

// K-pass inference over one set of samples (MC-Dropout): the position and direction encodings
// are computed once by Encode() and each RunPass() runs only the networks, with that pass's
// dropout masks. RunPass() gives the numbers Forward() gives for the same samples and mode.
class MultiPassEvaluator {
 public:
  virtual ~MultiPassEvaluator() = default;
  // Encodes n samples (positions in the unit box, unit directions), replacing the last ones.
  virtual void Encode(const float* positions_in_unit_box, const float* directions, int64_t n) = 0;
  // One pass over the encoded samples: writes out->sigma/rgb/beta (resized to n).
  virtual void RunPass(const DropoutMode& dropout, FieldOutput* out) = 0;
};

// The abstract dual-head field.
class Field {
 public:
  virtual ~Field() = default;

  // Type name ("HashGridField", "NerfMlpField").
  virtual std::string Type() const = 0;

  // A fresh workspace for Forward/Backward of this field.
  virtual std::unique_ptr<FieldWorkspace> MakeWorkspace() const = 0;

  // Evaluates n samples. positions_in_unit_box: n×3 in [0,1]^3; directions: n×3 unit.
  // Writes out->sigma/rgb/beta (resized). Keeps activations in `ws` for Backward().
  virtual void Forward(const float* positions_in_unit_box, const float* directions, int64_t n,
                       const DropoutMode& dropout, FieldOutput* out, FieldWorkspace* ws) = 0;

  // Back-propagates dL/dsigma (n), dL/drgb (n×3), dL/dbeta (n) of the last Forward() on `ws`
  // and ACCUMULATES into the parameter gradients. Any pointer may be null (treated as zeros).
  virtual void Backward(const float* d_sigma, const float* d_rgb, const float* d_beta,
                        FieldWorkspace* ws) = 0;

  // Density only (no colour branch, no dropout): for occupancy updates and mesh extraction.
  // Uses its own scratch (does not touch any workspace) and the field's thread pool: do not call
  // it from inside a task of that pool, nor concurrently from two threads while a pool is set.
  virtual void DensityOnly(const float* positions_in_unit_box, int64_t n, float* sigma) const = 0;

  // Density and β(x) without the colour branch, with the given dropout (for 3D uncertainty).
  // `beta` may be null. Same threading rules as DensityOnly.
  virtual void DensityAndBeta(const float* positions_in_unit_box, int64_t n,
                              const DropoutMode& dropout, float* sigma, float* beta) const = 0;

  // An evaluator that encodes once and runs the heads K times (see MultiPassEvaluator), using
  // `pool` (may be null) for its work; null when this field has no such path (callers then run
  // Forward() once per pass). It reads the field's parameters: do not train while it is in use.
  virtual std::unique_ptr<MultiPassEvaluator> MakeMultiPassEvaluator(ThreadPool* pool) {
    (void)pool;
    return nullptr;
  }

  // Every trainable block, in a fixed order (checkpoints store them in this order).
  virtual std::vector<ParameterBlock*> Parameters() = 0;

  // Starts a new gradient: dense blocks are zeroed; sparse blocks clear their touched lists.
  virtual void ZeroGrad() = 0;

  // The resolved configuration (every default filled in); MakeField(Config()) rebuilds it.
  virtual Json Config() const = 0;

  // Dropout probability p of the hidden layers (0: no dropout layers).
  virtual float DropoutProbability() const = 0;

  // FreeNeRF-style frequency annealing: progress in [0,1] (1 = all frequencies / levels on).
  virtual void SetFrequencyAnnealing(float progress) = 0;

  // Worker threads for Forward/Backward/DensityOnly (null: the calling thread only). Not owned;
  // the pool must outlive its use. The thread count fixes the chunking and so the exact result.
  virtual void SetThreadPool(ThreadPool* pool) = 0;

  // Bytes a Forward() (and the Backward() after it) keeps per sample in its workspace and
  // output: callers size their batches by it (a render chunk of the paper field at 192 samples
  // per ray needs ~10 KB per sample). The default is a conservative guess for small fields.
  virtual int64_t WorkspaceBytesPerSample() const { return 4096; }

  // Number of trainable floats.
  int64_t NumParameters();
};

// Builds a field from a JSON config with "otype": "HashGridField" or "NerfMlpField". Missing
// keys take their defaults (see dual_head_field.h); a bad value throws
// UserError naming the key. `seed` initialises the parameters.
std::unique_ptr<Field> MakeField(const Json& config, uint64_t seed = 0x5eedULL);

// Copies parameter values from `src` to `dst` (same config); throws InvariantError on mismatch.
void CopyParameters(Field& src, Field& dst);

}  // namespace plantnerf
