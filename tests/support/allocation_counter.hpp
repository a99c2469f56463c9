// Counts heap allocations: replaces malloc and friends (glibc lets an executable interpose them),
// so allocations by Eigen, the standard library and the worker threads are all counted. Include
// it in exactly one source file of a test program of its own (the replacement must not disturb
// other tests).
#pragma once

#include <atomic>
#include <cstdlib>

extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* p, size_t size);
void* __libc_memalign(size_t alignment, size_t size);
void __libc_free(void* p);
}

namespace prefmarl::testing {
inline std::atomic<bool> g_counting{false};
inline std::atomic<long> g_allocations{0};
// Not inlined, so that `break CountedAllocation` in gdb shows where an unexpected one comes from.
[[gnu::noinline]] inline void CountedAllocation() { g_allocations.fetch_add(1, std::memory_order_relaxed); }
inline void CountAllocation() {
  if (g_counting.load(std::memory_order_relaxed)) CountedAllocation();
}

// Allocations made by `step` on its third run (the first two warm the buffers up).
template <typename Step>
long AllocationsOfWarmedStep(const Step& step) {
  step();
  step();
  g_allocations = 0;
  g_counting = true;
  step();
  g_counting = false;
  return g_allocations.load();
}
}  // namespace prefmarl::testing

extern "C" {
void* malloc(size_t size) {
  prefmarl::testing::CountAllocation();
  return __libc_malloc(size);
}
void* calloc(size_t count, size_t size) {
  prefmarl::testing::CountAllocation();
  return __libc_calloc(count, size);
}
void* realloc(void* p, size_t size) {
  prefmarl::testing::CountAllocation();
  return __libc_realloc(p, size);
}
void* memalign(size_t alignment, size_t size) {
  prefmarl::testing::CountAllocation();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(size_t alignment, size_t size) {
  prefmarl::testing::CountAllocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, size_t alignment, size_t size) {
  prefmarl::testing::CountAllocation();
  *out = __libc_memalign(alignment, size);
  return *out ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}
