// The training checkpoint and the model it describes, as `render`, `uncertainty` and `mesh`
// read it.
#include <cstring>

#include "core/model/checkpoint.h"
#include "tests/fuzz/fuzz_targets.h"

namespace plantnerf::fuzz {
namespace {

// FNV-1a 64, the checkpoint's checksum (core/train/checkpoint.cc).
uint64_t Fnv1a(const char* data, size_t n) {
  uint64_t h = 1469598103934665603ULL;
  for (size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace

// Input: one mode byte, then the file. With mode bit 0 set the trailing checksum is recomputed,
// so mutations reach the parser behind the checksum check (a corrupt file is rejected there
// before anything is parsed; a hostile one can carry a valid checksum).
int FuzzCheckpoint(const uint8_t* data, size_t size) {
  QuietLogs();
  if (size < 1) return 0;
  std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  if ((data[0] & 1) && bytes.size() >= 8) {
    const uint64_t sum = Fnv1a(bytes.data(), bytes.size() - 8);
    std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
  }
  const std::filesystem::path file = ScratchDir("checkpoint") / "checkpoint.bin";
  WriteBytes(file, bytes);
  RunReader([&] {
    const model::Checkpoint checkpoint = model::ReadCheckpoint(file);
    // What `render`, `uncertainty` and `mesh` do next: build the model the checkpoint holds.
    const model::LoadedModel model = model::ModelFromCheckpoint(checkpoint);
    (void)model.View();
  });
  return 0;
}

}  // namespace plantnerf::fuzz
