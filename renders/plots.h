#pragma once
/// Trace plots of a recording: one PNG and one SVG per signal group (signal_groups.h),
/// drawn by PLplot with its cairo drivers (pngcairo, svgcairo); XY plots of arbitrary series
/// (WriteXyPlot) drawn by the same code.

#include <limits>
#include <string>
#include <vector>

#include "bench/record/recorder.h"
#include "renders/signal_groups.h"

namespace lb {

struct PlotOptions {
  int width = 1280;       ///< PNG width (px); the SVG has the same proportions.
  int height = 720;       ///< PNG height (px).
  int max_points = 4000;  ///< Per trace; denser traces keep their min/max envelope.
};

/// Writes `<dir>/<group id>.png` and `.svg` for every group of PlotGroups(rec, units):
/// x axis "time (s)", y axis "<name> (<unit>)", title "<title>: <group title>", a legend,
/// references dashed. Files go through `.partial` names and renames. Returns the files
/// written. Throws RenderError if the directory cannot be created or PLplot lacks the cairo
/// drivers; an empty recording writes nothing.
///
/// PLplot keeps its state (current stream, device table, colour maps) in process globals
/// and is not thread-safe, so every PLplot call in this library runs under one process-wide
/// mutex; runs rendering in parallel threads wait for each other only while plotting.
std::vector<std::string> WritePlots(const Recording& rec, const UnitMap& units,
                                    const std::string& dir, const std::string& title,
                                    const PlotOptions& options = {});

/// Same for explicitly chosen groups.
std::vector<std::string> WritePlotGroups(const Recording& rec,
                                         const std::vector<SignalGroup>& groups,
                                         const std::string& dir, const std::string& title,
                                         const PlotOptions& options = {});

/// One line of an XY plot (WriteXyPlot). x and y have the same length; a point where x or y
/// is not finite (or x <= 0 on a log x axis) is not drawn and breaks the line there. Series
/// longer than PlotOptions::max_points are decimated like the traces (the min and max of y
/// per run of consecutive points).
struct XySeries {
  std::string label;  ///< Legend text; "" leaves the series out of the legend.
  std::vector<double> x, y;
  bool dashed = false;   ///< Dashed and thinner (references, targets, limits); else solid.
  bool markers = false;  ///< Small dots at the samples (raw, sparse data) instead of a line;
                         ///< takes precedence over `dashed`.
  /// Palette index of the colour (PaletteColor); -1 = the series' position. Two series with
  /// the same index draw a line with markers in one colour.
  int colour = -1;
};

/// A plot of arbitrary XY series on one pair of axes (phase planes, comparisons, design
/// curves), drawn by the same code as the trace plots: same fonts, grid, legend (one row
/// above the axes, at most 12 entries) and file handling. Both axis ranges are fitted to the
/// finite points (padded 5 %, widened to nice numbers; in log10 x on a log axis).
struct XyPlot {
  std::string title;    ///< Above the axes.
  std::string x_label;  ///< e.g. "time (s)", "error e (rad)".
  std::string y_label;
  std::vector<XySeries> series;  ///< Drawn in order, colours PaletteColor(0), (1), ...
  bool log_x = false;            ///< Logarithmic x axis (positive x only).
  bool log_y = false;            ///< Logarithmic y axis (positive y only).
  /// Fixed y range (y_min < y_max, both finite): the axes show only it and lines leaving it
  /// are clipped at the frame (e.g. an unstable response among stable ones). Default: the
  /// finite data, padded 5 % and rounded.
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
};

/// Writes `<dir>/<id>.png` and `<dir>/<id>.svg` (through `.partial` names, creating `dir`)
/// and returns them. Throws RenderError as WritePlotGroups (directory, missing cairo
/// drivers), and std::invalid_argument, before touching the disk, if a series' x and y sizes
/// differ, no series has a finite point (with x > 0 on a log axis) or `id` is empty.
std::vector<std::string> WriteXyPlot(const XyPlot& plot, const std::string& dir,
                                     const std::string& id, const PlotOptions& options = {});

}  // namespace lb
