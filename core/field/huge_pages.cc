#include "core/field/huge_pages.h"

#include <sys/mman.h>

#include <cstdint>

namespace plantnerf {

void AssignHugePages(std::vector<float>* v, size_t n, float value) {
  constexpr size_t kHuge = size_t{2} << 20;
  std::vector<float>().swap(*v);
  if (n * sizeof(float) < 2 * kHuge) {
    v->assign(n, value);
    return;
  }
  // reserve() allocates without touching (large blocks come from mmap, i.e. fresh zero pages),
  // so the advice applies before the first fault.
  v->reserve(n);
  const uintptr_t begin = reinterpret_cast<uintptr_t>(v->data());
  const uintptr_t end = begin + n * sizeof(float);
  const uintptr_t aligned = (begin + kHuge - 1) & ~(kHuge - 1);
  if (end > aligned + kHuge) {
#ifdef MADV_HUGEPAGE
    madvise(reinterpret_cast<void*>(aligned), (end - aligned) & ~(kHuge - 1), MADV_HUGEPAGE);
#endif
  }
  v->assign(n, value);
}

}  // namespace plantnerf
