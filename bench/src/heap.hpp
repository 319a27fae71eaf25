// Allocator tuning for the bench's runs (internal to the bench library).
#pragma once

namespace sail::bench {

// A lockstep run builds and frees recording buffers of megabytes (the bus log, the GPS and
// VSL streams, the time series), and a sweep does so run after run on several threads.
// glibc by default grows and shrinks its heaps a few pages at a time (brk, mprotect,
// madvise), so every run faults its buffers in again, and in a process with several
// threads each such change interrupts the other cores to flush their TLBs. Padding each
// grow and trim by 16 MiB keeps the pages mapped for the next run: BM_LockstepRecorded
// +17%, BM_Sweep two threads 1.95x one instead of 1.7x. Process-wide, once, glibc only;
// the cost is up to 16 MiB per heap (one per worker thread) kept mapped after frees.
void keep_heap_mapped();

}  // namespace sail::bench
