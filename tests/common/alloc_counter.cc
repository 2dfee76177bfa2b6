#include "tests/common/alloc_counter.h"

#include <cstddef>
#include <cstdlib>
#include <new>

namespace lb::testing {
bool count_allocations = false;
long allocations = 0;
}  // namespace lb::testing

// Every replaceable global operator new and operator delete is replaced here, all on
// malloc/posix_memalign and free. Replacing only some of them pairs ours with the runtime's
// others (e.g. our malloc-based `new` with the library's `delete[]`), which AddressSanitizer
// reports as alloc-dealloc-mismatch; with all of them replaced every pair matches.
namespace {

/// Allocates `size` bytes (alignment `align`, 0 = malloc's), counting the call; on failure
/// calls the new-handler and retries as the standard operator new does, and throws
/// std::bad_alloc when there is no handler.
void* Allocate(std::size_t size, std::size_t align) {
  if (lb::testing::count_allocations) ++lb::testing::allocations;
  if (size == 0) size = 1;
  for (;;) {
    void* p = nullptr;
    if (align == 0) {
      p = std::malloc(size);
    } else if (posix_memalign(&p, align < sizeof(void*) ? sizeof(void*) : align, size) != 0) {
      p = nullptr;
    }
    if (p != nullptr) return p;
    std::new_handler handler = std::get_new_handler();
    if (handler == nullptr) throw std::bad_alloc();
    handler();
  }
}

/// The nothrow forms: nullptr instead of an exception.
void* AllocateNoThrow(std::size_t size, std::size_t align) noexcept {
  try {
    return Allocate(size, align);
  } catch (...) {
    return nullptr;
  }
}

}  // namespace

void* operator new(std::size_t size) { return Allocate(size, 0); }
void* operator new[](std::size_t size) { return Allocate(size, 0); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return AllocateNoThrow(size, 0);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return AllocateNoThrow(size, 0);
}
void* operator new(std::size_t size, std::align_val_t align) {
  return Allocate(size, static_cast<std::size_t>(align));
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return Allocate(size, static_cast<std::size_t>(align));
}
void* operator new(std::size_t size, std::align_val_t align, const std::nothrow_t&) noexcept {
  return AllocateNoThrow(size, static_cast<std::size_t>(align));
}
void* operator new[](std::size_t size, std::align_val_t align, const std::nothrow_t&) noexcept {
  return AllocateNoThrow(size, static_cast<std::size_t>(align));
}

void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
