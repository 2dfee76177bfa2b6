/* loopbench controller plugins: the C ABI of a shared library that holds controllers.
 *
 * A plugin is a shared library (`.so`) that exports one function, `loopbench_plugin_entry`,
 * returning a `loopbench_plugin` table: the ABI version it was compiled against and the
 * controllers it holds (one library may hold several). The bench loads it with
 * dlopen(RTLD_NOW | RTLD_LOCAL) when a scenario says
 *
 *   [controller]
 *   type = "plugin"
 *   [controller.params]
 *   library = "build/liblead_lag.so"   # relative to the scenario file
 *   name = "lead_lag"                  # a controller of the library
 *   gain = 400.0                       # the plugin's own parameters, checked against its table
 *
 * and keeps it loaded while any controller made from it exists.
 *
 * Plain C (C89 and C99 compilers, and C++ through the extern "C" guard). Every pointer that
 * the plugin returns from loopbench_plugin_entry (the tables, the strings) must stay valid
 * until the library is unloaded: use static storage. Every pointer the bench passes in is
 * valid only during the call; copy what you keep.
 *
 * Units: the bench works in SI units. A measurement y/<element>/<quantity> or a reference
 * r/... is in the unit of its channel (m, rad, m/s, ...); a command u/... in the unit of the
 * actuator (N, N*m, V, ...). The channel names tell the plugin which is which.
 *
 * Threads: one controller handle is only used by one thread at a time; different handles may
 * be used from different threads at once (a sweep runs scenarios in parallel), so a plugin
 * must keep its state in the handle, never in globals.
 */
#ifndef LOOPBENCH_PLUGIN_H_
#define LOOPBENCH_PLUGIN_H_

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The ABI version of this header. The bench refuses a library whose
 * loopbench_plugin.abi_version differs (an incompatible layout of these structs or of the
 * function signatures changes this number). */
#define LOOPBENCH_PLUGIN_ABI_VERSION 1

/* The name of the one symbol a plugin exports. */
#define LOOPBENCH_PLUGIN_ENTRY_SYMBOL "loopbench_plugin_entry"

/* One parameter of a controller, as `loopbench describe` lists it and as the scenario's
 * [controller.params] is checked against. Every parameter is a number (double); an integer or
 * a switch is a number with bounds (e.g. min 0, max 1). */
typedef struct loopbench_param {
  const char* key;      /* TOML key, [A-Za-z_][A-Za-z0-9_]*; not "library" or "name". */
  const char* unit;     /* SI unit of the value ("N/m", "s", "-" for none). Never NULL. */
  double default_value; /* Value when the scenario does not set it; within [min, max]. */
  const char* doc;      /* One line: what it means. Never NULL. */
  double min;           /* Smallest allowed value (inclusive); -HUGE_VAL for none. */
  double max;           /* Largest allowed value (inclusive); HUGE_VAL for none. */
} loopbench_param;

/* One controller of the library: u_k = C(y_k, r_k), called every `period` seconds; the bench
 * holds each command for one period (zero-order hold). */
typedef struct loopbench_controller {
  const char* name;    /* Selected by controller.params.name; unique within the library. */
  const char* summary; /* One line for `loopbench describe`. */
  const loopbench_param* params; /* Parameter table (static storage), `param_count` entries. */
  size_t param_count;

  /* Makes a controller bound to the given channels. Returns an opaque handle, or NULL on
   * failure after writing a NUL-terminated message of at most `error_size` bytes (including
   * the NUL) to `error` (e.g. "no measurement y/cart/position for the command u/cart/force;
   * measurements: y/cart/velocity"); the bench shows it and the run exits with status 2.
   *   keys, values, param_count: every declared parameter, in the order of `params`, with the
   *     scenario's value or the default (the bench has checked names and bounds).
   *   measurements, measurement_count: names of y (order of the y vector passed to step).
   *   references, reference_count: names of r (order of r).
   *   commands, command_count: names of u (order of u; step writes every entry).
   *   period: sample time T_s (s), > 0.
   * The arrays and strings are owned by the bench and valid during the call only. May
   * allocate; the bench calls it before the run, never in the loop. */
  void* (*create)(const char* const* keys, const double* values, size_t param_count,
                  const char* const* measurements, size_t measurement_count,
                  const char* const* references, size_t reference_count,
                  const char* const* commands, size_t command_count, double period,
                  char* error, size_t error_size);

  /* Back to the state right after create (filters, integrators, past samples cleared). */
  void (*reset)(void* handle);

  /* One sample at time t (s): reads y[0..measurement_count) and r[0..reference_count), writes
   * every u[0..command_count). The arrays are the bench's, valid during the call. Must not
   * allocate, block, or call back into the bench. A plugin that cannot go on writes a
   * non-finite command (NaN): the run then ends as `diverged` at that time, naming the
   * channel, as for any controller, and the bench prints last_error(handle). */
  void (*step)(void* handle, double t, const double* y, const double* r, double* u);

  /* Frees the handle (never NULL). */
  void (*destroy)(void* handle);

  /* Optional (may be NULL): why the handle last wrote a non-finite command, a NUL-terminated
   * string owned by the handle and valid until its next call, or "" for no message. The bench
   * calls it once, when the controller is destroyed after a step wrote a non-finite command,
   * and prints it on stderr. */
  const char* (*last_error)(void* handle);
} loopbench_controller;

/* What loopbench_plugin_entry returns (static storage). */
typedef struct loopbench_plugin {
  int abi_version; /* LOOPBENCH_PLUGIN_ABI_VERSION of the header the library was built with. */
  const loopbench_controller* controllers; /* `controller_count` controllers. */
  size_t controller_count;
} loopbench_plugin;

/* The entry point every plugin defines, with C linkage and visible in the dynamic symbol
 * table:
 *   C:   LOOPBENCH_PLUGIN_EXPORT const loopbench_plugin* loopbench_plugin_entry(void) {...}
 *   C++: extern "C" LOOPBENCH_PLUGIN_EXPORT const loopbench_plugin* loopbench_plugin_entry();
 * A C++ plugin must not let an exception leave any of these functions. */
typedef const loopbench_plugin* (*loopbench_plugin_entry_fn)(void);

#if defined(_WIN32)
#define LOOPBENCH_PLUGIN_EXPORT __declspec(dllexport)
#else
#define LOOPBENCH_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
} /* extern "C" */
#endif

#endif /* LOOPBENCH_PLUGIN_H_ */
