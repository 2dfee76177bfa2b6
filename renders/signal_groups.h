#pragma once
/// Which recorded signals are drawn together: the groups of the trace plots (plots/) and of
/// the live trace panel in the video. Channel names follow `<role>/<element>/<quantity>`
/// (bench/core/signal.h): r reference, y measurement, u command, w disturbance, x truth.

#include <map>
#include <string>
#include <vector>

#include "bench/record/recorder.h"

namespace lb {

/// Units by channel name (e.g. from a run's summary.json); overrides Channel::unit, which a
/// Recording read back from CSV does not carry.
using UnitMap = std::map<std::string, std::string>;

/// Distinct colours of the series palette (PaletteColor in overlay.h; index i and i + 8 share
/// one). A group of controller-owned channels holds at most this many traces.
inline constexpr int kPaletteColors = 8;

/// The role of a trace within its group (drives colour and line style).
enum class TraceRole { kReference, kMeasured, kTrue, kCommand, kError, kOther };

/// One drawn signal: a recording column, or the difference of two (`minus` >= 0).
struct GroupTrace {
  int column = -1;
  int minus = -1;     ///< Column subtracted from `column`, or -1.
  std::string label;  ///< Legend text, e.g. "reference", "u/joint1/torque".
  TraceRole role = TraceRole::kOther;
};

/// Signals drawn on one pair of axes, all in the same unit.
struct SignalGroup {
  std::string id;     ///< File-name-safe: "joint1_angle", "commands", "errors".
  std::string title;  ///< "joint1 angle", "commands", "tracking errors".
  std::string unit;   ///< The common unit ("" if unknown).
  std::vector<GroupTrace> traces;
  /// Axis label: "<title> (<unit>)", or the channel name alone for a one-channel group.
  std::string AxisLabel() const;
};

/// Index of channel `name` in `rec` or -1 (same as Recording::Find, here so that renders do
/// not link the recorder).
int FindChannel(const Recording& rec, const std::string& name);
/// The unit of column `c`: `units` first, then the channel's own, else "".
std::string ChannelUnit(const Recording& rec, int c, const UnitMap& units);
/// Value of a trace at row `i` (the difference for error traces).
double TraceValue(const Recording& rec, const GroupTrace& trace, size_t i);

/// Groups of the trace plots: what the run measures first, then what drove it. In order:
/// - per measured quantity E/Q (y/E/Q, or a reference r/E/Q tracked on its truth x/E/Q alone):
///   r/E/Q if any, y/E/Q, x/E/Q ("E_Q"); those with a reference first, in reference order,
///   then the others in the order of their y/E/Q channels (the model's sensor order);
/// - a reference with no output and no command of its own E/Q, alone ("E_Q");
/// - commands u/* ("commands", one group per unit), then the references they are the
///   open-loop output of: r/E/Q with u/E/Q and no y/E/Q or x/E/Q (a command source), which
///   is drawn with its command and never as a group of its own;
/// - tracking errors r - x (or r - y without truth) per tracked reference ("errors", per unit);
/// - the true channels of quantities nothing measures (a motor's angle, rate and current, an
///   actuator's effort, a tool point, a transfer function's states), per element and unit
///   ("E_Q", or "E" for several quantities such as a point's x, y, z);
/// - disturbances w/* ("disturbances", per unit);
/// - controller internals c/*, one group per family (ControllerFamily) of one element and
///   unit: "controller_gain" (c/E/gain_a3, gain_d3, ...), "controller_weight" (weight1..5),
///   "controller_c_d" (c0, c1, d1, d2), or a quantity alone ("controller_jacobian");
///   "controller_<element>_<family>" when several elements own channels; a family of more
///   than kPaletteColors channels is split ("_2", ...), so no colour repeats in a plot.
/// Every recorded channel is in exactly one group (errors aside); ids are unique.
std::vector<SignalGroup> PlotGroups(const Recording& rec, const UnitMap& units = {});

/// The family of controller-owned quantity `quantity` among `quantities` (the quantities of
/// the same element and unit): its trailing digits removed ("weight3" -> "weight"), then the
/// part before the last '_' if at least two quantities share it ("gain_a3", "gain_d1" ->
/// "gain"; "identification_error" alone stays itself); one-letter families (indexed
/// coefficients such as c0, c1 and d1, d2) form one family named by their letters ("c_d").
std::string ControllerFamily(const std::string& quantity,
                             const std::vector<std::string>& quantities);

/// Groups of the live trace panel. With `signals` empty: the measured-quantity groups of
/// PlotGroups (reference, measured, true), up to `max_groups` - 1 (without any, the groups of
/// true channels), then the commands of the first unit with their command-source references
/// ("<quantity> commands", labelled by element). Otherwise the named channels, grouped by
/// element and quantity across r/y/x (r/joint1/angle with x/joint1/angle), commands and
/// disturbances by unit, controller internals by family as in PlotGroups. Throws ConfigError naming `key` and the recorded channels for an
/// unknown name.
std::vector<SignalGroup> OverlayGroups(const Recording& rec, const UnitMap& units,
                                       const std::vector<std::string>& signals, int max_groups = 4,
                                       const std::string& key = "render.signals");

}  // namespace lb
