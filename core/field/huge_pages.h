// Large parameter buffers (hash tables, their gradients, optimiser moments) are touched at random;
// with 4 KiB pages nearly every access is a TLB miss (expensive under virtualisation). This helper
// sizes a std::vector so that its storage is backed by transparent huge pages where the kernel
// allows it (madvise mode), and is a plain resize elsewhere.
#pragma once

#include <cstddef>
#include <vector>

namespace plantnerf {

// Replaces *v by n copies of `value`, asking for huge pages before the memory is first touched.
// Use it for buffers of several MiB (core/train may use it for Adam moments of the hash table).
void AssignHugePages(std::vector<float>* v, size_t n, float value = 0.0f);

}  // namespace plantnerf
