/* Test-only plugins, one per failure mode, chosen by a compile definition (tests/plugin/
 * CMakeLists.txt builds each as its own library). Written in C89 to check that
 * loopbench_plugin.h is plain C89.
 *   BROKEN_NO_ENTRY     exports no loopbench_plugin_entry (a library that is not a plugin)
 *   BROKEN_WRONG_ABI    reports ABI version LOOPBENCH_PLUGIN_ABI_VERSION + 1
 *   BROKEN_CREATE_FAILS create returns NULL with the message "test plugin refuses: ..."
 *   BROKEN_NAN_COMMAND  u = gain (r - y) until t >= nan_after (s), then NaN, with a message
 *                       from last_error
 *   BROKEN_BAD_DEFAULT  declares gain with default 500 outside its bounds [-100, 100] */
#include "loopbench_plugin.h"

#include <stdio.h>
#include <stdlib.h>

typedef struct state {
  double gain, nan_after;
  size_t ny, nr, nu;
} state;

static double value_of(const char* const* keys, const double* values, size_t n, const char* key) {
  size_t i;
  for (i = 0; i < n; ++i) {
    const char* a = keys[i];
    const char* b = key;
    while (*a && *a == *b) {
      ++a;
      ++b;
    }
    if (*a == *b) return values[i];
  }
  return 0;
}

static void* create(const char* const* keys, const double* values, size_t n,
                    const char* const* y, size_t ny, const char* const* r, size_t nr,
                    const char* const* u, size_t nu, double period, char* error,
                    size_t error_size) {
#ifndef BROKEN_CREATE_FAILS
  state* s;
#endif
  (void)y;
  (void)r;
  (void)u;
  (void)period;
#ifdef BROKEN_CREATE_FAILS
  (void)keys;
  (void)values;
  (void)n;
  (void)ny;
  (void)nr;
  (void)nu;
  if (error_size > 0) {
    /* C89 has no snprintf: a fixed message that fits the bench's 1024-byte buffer. */
    sprintf(error, "test plugin refuses: gain %g is not allowed here",
            value_of(keys, values, n, "gain"));
  }
  return NULL;
#else
  (void)error;
  (void)error_size;
  s = (state*)malloc(sizeof(state));
  if (!s) return NULL;
  s->gain = value_of(keys, values, n, "gain");
  s->nan_after = value_of(keys, values, n, "nan_after");
  s->ny = ny;
  s->nr = nr;
  s->nu = nu;
  return s;
#endif
}

static void reset(void* handle) { (void)handle; }

/* u_i = gain (r_0 - y_0) (or NaN from t >= nan_after with BROKEN_NAN_COMMAND). */
static void step(void* handle, double t, const double* y, const double* r, double* u) {
  const state* s = (const state*)handle;
  size_t i;
  double v = s->gain * ((s->nr ? r[0] : 0.0) - (s->ny ? y[0] : 0.0));
#ifdef BROKEN_NAN_COMMAND
  if (t >= s->nan_after) {
    volatile double zero = 0.0;
    v = zero / zero;
  }
#else
  (void)t;
#endif
  for (i = 0; i < s->nu; ++i) u[i] = v;
}

static void destroy(void* handle) { free(handle); }

static const char* last_error(void* handle) {
  (void)handle;
  return "test plugin: NaN on purpose after nan_after";
}

static const loopbench_param params[] = {
#ifdef BROKEN_BAD_DEFAULT
    {"gain", "-", 500.0, "u = gain (r - y)", -100.0, 100.0},
#else
    {"gain", "-", 1.0, "u = gain (r - y)", -100.0, 100.0},
#endif
    {"nan_after", "s", 0.5, "time from which the NaN variant writes NaN", 0.0, 1e6},
};

static const loopbench_controller controllers[] = {
    {"broken", "a test plugin", params, 2, create, reset, step, destroy, last_error},
};

#ifdef BROKEN_WRONG_ABI
#define TEST_ABI (LOOPBENCH_PLUGIN_ABI_VERSION + 1)
#else
#define TEST_ABI LOOPBENCH_PLUGIN_ABI_VERSION
#endif

static const loopbench_plugin plugin = {TEST_ABI, controllers, 1};

#ifdef BROKEN_NO_ENTRY
/* A shared library with a different entry name: not a loopbench plugin. */
LOOPBENCH_PLUGIN_EXPORT const loopbench_plugin* some_other_entry(void) { return &plugin; }
#else
LOOPBENCH_PLUGIN_EXPORT const loopbench_plugin* loopbench_plugin_entry(void) { return &plugin; }
#endif
