#include "heap.hpp"

#include <mutex>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace sail::bench {

void keep_heap_mapped() {
#if defined(__GLIBC__)
  static std::once_flag once;
  std::call_once(once, [] { mallopt(M_TOP_PAD, 16 << 20); });
#endif
}

}  // namespace sail::bench
