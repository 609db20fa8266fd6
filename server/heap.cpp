#include "server/heap.h"

#include <malloc.h>

namespace camdepth::server {

void keep_freed_blocks_in_heap() {
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
  mallopt(M_ARENA_MAX, 2);
}

}  // namespace camdepth::server
