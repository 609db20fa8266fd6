#pragma once
// The daemon's heap policy, shared with the benchmark that measures the daemon's work
// in-process (bench/service_latency.cpp) so that both pay the same for memory.

namespace camdepth::server {

// Requests allocate megabytes (images, maps, encoded files, base64, the body) and free them
// again. glibc would hand such blocks back to the kernel each time, and touching fresh pages
// costs more here than the encoding itself (about 2 ms per MB on the development machine);
// this keeps them in the heap for the next request instead, in two arenas rather than one per
// HTTP thread. The scheduler gives them back once the service is idle (malloc_trim).
void keep_freed_blocks_in_heap();

}  // namespace camdepth::server
