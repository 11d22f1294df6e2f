#include "alloc_counter.hpp"

#include <atomic>
#include <cstddef>

namespace {
// Initial-exec TLS of the executable: reading it allocates nothing, even inside malloc.
thread_local std::uint64_t g_thread_allocations = 0;
std::atomic<std::uint64_t> g_process_allocations{0};

void Count() {
  ++g_thread_allocations;
  g_process_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

namespace foresight::testing {
std::uint64_t ThreadAllocationCount() { return g_thread_allocations; }
std::uint64_t ProcessAllocationCount() { return g_process_allocations.load(std::memory_order_relaxed); }
}  // namespace foresight::testing

#ifdef FORESIGHT_SANITIZER_ALLOCATOR
// The sanitizers own malloc: count through their hook, installed before main.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, std::size_t),
                                                         void (*free_hook)(const volatile void*));
namespace {
void OnMalloc(const volatile void*, std::size_t) { Count(); }
void OnFree(const volatile void*) {}
const int g_hooks_installed = __sanitizer_install_malloc_and_free_hooks(OnMalloc, OnFree);
}  // namespace
#else
// glibc's own allocator under its internal names; these definitions in the executable take
// precedence over libc's for every caller, shared libraries included.
// NOLINTBEGIN(bugprone-reserved-identifier): these are glibc's names, declared to be called.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);
// NOLINTEND(bugprone-reserved-identifier)

void* malloc(std::size_t size) {
  Count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  Count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  Count();
  return __libc_realloc(p, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  Count();
  return __libc_memalign(alignment, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  Count();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return 22;  // EINVAL
  Count();
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) { __libc_free(p); }
}
#endif
