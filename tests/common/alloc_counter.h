#pragma once
// Counts global heap allocations in a test binary that links lb_test_alloc_counter (it
// replaces every form of the global operator new and operator delete: plain, array, nothrow,
// aligned, sized), so tests can assert that a step loop allocates nothing.

namespace lb::testing {

/// While true, every global operator new call (any form) increments `allocations`.
extern bool count_allocations;
extern long allocations;

}  // namespace lb::testing
