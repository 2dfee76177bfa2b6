#include "renders/overlay.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace lb {
namespace {

constexpr Rgba kInk{0.13f, 0.14f, 0.16f, 1};
constexpr Rgba kMutedInk{0.38f, 0.40f, 0.44f, 1};
constexpr Rgba kPanelBg{0.985f, 0.987f, 0.99f, 1};
constexpr Rgba kPlotBg{1, 1, 1, 1};
constexpr Rgba kFrame{0.78f, 0.80f, 0.83f, 1};
constexpr Rgba kGridLine{0.90f, 0.91f, 0.93f, 1};
constexpr Rgba kCursor{0.55f, 0.57f, 0.62f, 0.6f};

}  // namespace

FontSizes FontSizesFor(int h) {
  const auto size = [h](double divisor, int lo) {
    return std::max(lo, static_cast<int>(std::lround(h / divisor)));
  };
  return {size(52, 10), size(44, 11), size(33, 13)};
}

Rgba PaletteColor(int i) {
  static constexpr Rgba kPalette[] = {{0.12f, 0.47f, 0.71f, 1}, {0.84f, 0.15f, 0.16f, 1},
                                      {0.17f, 0.63f, 0.17f, 1}, {0.58f, 0.40f, 0.74f, 1},
                                      {0.55f, 0.34f, 0.29f, 1}, {0.89f, 0.47f, 0.76f, 1},
                                      {0.09f, 0.75f, 0.81f, 1}, {0.74f, 0.74f, 0.13f, 1}};
  static_assert(sizeof(kPalette) / sizeof(kPalette[0]) == kPaletteColors);
  return kPalette[((i % kPaletteColors) + kPaletteColors) % kPaletteColors];
}

Rgba TraceColor(TraceRole role, int index) {
  switch (role) {
    case TraceRole::kReference:
      return {0.30f, 0.31f, 0.34f, 1};
    case TraceRole::kTrue:
      return {0.12f, 0.47f, 0.71f, 1};
    case TraceRole::kMeasured:
      return index == 0 ? Rgba{0.12f, 0.47f, 0.71f, 1} : Rgba{1.0f, 0.50f, 0.05f, 1};
    default:
      return PaletteColor(index);
  }
}

double NiceStep(double span, int count) {
  if (!(span > 0) || !std::isfinite(span)) return 1;
  const double raw = span / std::max(count, 1);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

void NiceRange(double* lo, double* hi, double* step, int count) {
  if (!std::isfinite(*lo) || !std::isfinite(*hi)) {
    *lo = -1;
    *hi = 1;
  }
  if (*hi - *lo < 1e-12 * std::max(1.0, std::abs(*hi))) {
    const double pad = std::abs(*hi) > 0 ? 0.5 * std::abs(*hi) : 1;
    *lo -= pad;
    *hi += pad;
  }
  *step = NiceStep(*hi - *lo, count);
  *lo = std::floor(*lo / *step + 1e-9) * *step;
  *hi = std::ceil(*hi / *step - 1e-9) * *step;
}

std::string FormatTick(double value, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  if (std::abs(value) < 0.5 * step) value = 0;
  return fmt::format("{:.{}f}", value, decimals);
}

TracePanel::TracePanel(std::vector<PanelSource> sources, std::vector<SignalGroup> groups,
                       double t_end, double window)
    : t_end_(t_end > 0 ? t_end : 1), window_(window) {
  if (sources.empty() || !sources[0].recording) return;
  const Recording& first = *sources[0].recording;
  const bool parity = sources.size() > 1;
  for (const SignalGroup& g : groups) {
    Plot plot;
    plot.title = g.unit.empty() ? g.title : fmt::format("{} ({})", g.title, g.unit);
    int index = 0;
    for (const GroupTrace& gt : g.traces) {
      const float width = gt.role == TraceRole::kReference ? 1.6f : 2.0f;
      const float dash = gt.role == TraceRole::kReference ? 7.0f : 0.0f;
      if (!parity) {
        plot.traces.push_back({&first, gt, gt.label,
                               TraceColor(gt.role, gt.role == TraceRole::kMeasured
                                                       ? static_cast<int>(g.traces.size()) - 1
                                                       : index),
                               width, dash});
        ++index;
        continue;
      }
      // Parity: the reference once, then this output from every source in its colour.
      if (gt.role == TraceRole::kReference) {
        plot.traces.push_back({&first, gt, "reference", TraceColor(gt.role, 0), width, dash});
        continue;
      }
      for (size_t s = 0; s < sources.size(); ++s) {
        const Recording* rec = sources[s].recording;
        GroupTrace mapped = gt;
        mapped.column = FindChannel(*rec, first.channels[gt.column].name);
        mapped.minus = gt.minus >= 0 ? FindChannel(*rec, first.channels[gt.minus].name) : -1;
        if (mapped.column < 0) continue;
        const std::string label =
            g.traces.size() > 2 ? sources[s].label + " " + gt.label : sources[s].label;
        plot.traces.push_back({rec, mapped, label, PaletteColor(static_cast<int>(s)), width,
                               index > 0 && g.traces.size() > 2 ? 4.0f : 0.0f});
      }
      ++index;
    }
    // Fixed y range over the whole run.
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Trace& tr : plot.traces) {
      for (size_t i = 0; i < tr.rec->rows(); ++i) {
        const double v = TraceValue(*tr.rec, tr.trace, i);
        if (!std::isfinite(v)) continue;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    if (lo <= hi) {
      const double pad = 0.06 * (hi - lo);
      lo -= pad;
      hi += pad;
    }
    NiceRange(&lo, &hi, &plot.y_step, 4);
    plot.y_min = lo;
    plot.y_max = hi;
    if (!plot.traces.empty()) plots_.push_back(std::move(plot));
  }
}

void TracePanel::TimeAxis(double t, double* t0, double* t1) const {
  *t1 = window_ > 0 ? std::max(t, window_) : t_end_;
  *t0 = window_ > 0 ? *t1 - window_ : 0;
}

std::vector<TracePanel::Box> TracePanel::Layout(Canvas* canvas, const PixelRect& rect,
                                                const FontSizes& fonts) const {
  std::vector<Box> boxes;
  const int n = static_cast<int>(plots_.size());
  if (n == 0) return boxes;
  const float pad = std::round(0.6f * fonts.normal);
  const float bottom = 2.2f * fonts.small + pad;  // x tick labels and "time (s)"
  const float x = rect.x + pad;
  const float w = rect.width - 2 * pad;
  const float top = rect.y + pad;
  const float avail = rect.height - 2 * pad - bottom;
  const float gap = std::round(0.5f * fonts.normal);
  const float h = (avail - gap * (n - 1)) / n;
  for (int i = 0; i < n; ++i) {
    const Plot& plot = plots_[i];
    Box b;
    b.x = x;
    b.y = top + i * (h + gap);
    b.w = w;
    b.h = h;
    const float title_h = 1.35f * fonts.normal;
    b.legend_y = b.y + title_h + 0.9f * fonts.small;
    float label_w = 0;
    for (double v = plot.y_min; v <= plot.y_max + 1e-9 * plot.y_step; v += plot.y_step) {
      label_w = std::max(
          label_w, canvas->TextWidth(FormatTick(v, plot.y_step), FontFace::kRegular, fonts.small));
    }
    label_w += 0.5f * fonts.small;
    b.ax = std::round(x + label_w);
    b.ay = std::round(b.legend_y + 0.6f * fonts.small);
    b.aw = std::round(x + w - b.ax);
    b.ah = std::round(b.y + h - b.ay);
    b.x_labels = i == n - 1;
    boxes.push_back(b);
  }
  return boxes;
}

void TracePanel::Draw(Canvas* canvas, const PixelRect& rect, double t,
                      const FontSizes& fonts) const {
  canvas->FillRect(rect.x, rect.y, rect.width, rect.height, kPanelBg);
  canvas->FillRect(rect.x, rect.y, 1, rect.height, kFrame);
  DrawAxes(canvas, rect, t, fonts);
  DrawTraces(canvas, rect, -1, t, fonts);
  DrawDynamic(canvas, rect, t, fonts);
}

void TracePanel::DrawStatic(Canvas* canvas, const PixelRect& rect, const FontSizes& fonts) const {
  canvas->FillRect(rect.x, rect.y, rect.width, rect.height, kPanelBg);
  canvas->FillRect(rect.x, rect.y, 1, rect.height, kFrame);
  if (!scrolling()) DrawAxes(canvas, rect, 0, fonts);
}

void TracePanel::DrawAxes(Canvas* canvas, const PixelRect& rect, double t,
                          const FontSizes& fonts) const {
  double t0, t1;
  TimeAxis(t, &t0, &t1);
  const std::vector<Box> boxes = Layout(canvas, rect, fonts);
  for (size_t i = 0; i < boxes.size(); ++i) {
    const Plot& plot = plots_[i];
    const Box& b = boxes[i];
    canvas->Text(b.x, b.y + 0.95f * fonts.normal, plot.title, FontFace::kBold, fonts.normal, kInk);
    if (b.aw < 10 || b.ah < 10) continue;
    canvas->FillRect(b.ax, b.ay, b.aw, b.ah, kPlotBg);
    const auto px = [&](double tt) {
      return static_cast<float>(b.ax + (tt - t0) / (t1 - t0) * b.aw);
    };
    const auto py = [&](double v) {
      return static_cast<float>(b.ay + b.ah - (v - plot.y_min) / (plot.y_max - plot.y_min) * b.ah);
    };
    for (double v = plot.y_min; v <= plot.y_max + 1e-9 * plot.y_step; v += plot.y_step) {
      const float gy = std::round(py(v)) + 0.5f;
      canvas->Line(b.ax, gy, b.ax + b.aw, gy, 1, kGridLine);
      canvas->Text(b.ax - 0.35f * fonts.small, gy + 0.35f * fonts.small, FormatTick(v, plot.y_step),
                   FontFace::kRegular, fonts.small, kMutedInk, Align::kRight);
    }
    const double xs = NiceStep(t1 - t0, std::max(2, static_cast<int>(b.aw / (5.0f * fonts.small))));
    for (double tt = std::ceil(t0 / xs - 1e-9) * xs; tt <= t1 + 1e-9 * xs; tt += xs) {
      const float gx = std::round(px(tt)) + 0.5f;
      canvas->Line(gx, b.ay, gx, b.ay + b.ah, 1, kGridLine);
      if (b.x_labels) {
        // Tick labels stay inside the panel.
        const std::string label = FormatTick(tt, xs);
        const float half = 0.5f * canvas->TextWidth(label, FontFace::kRegular, fonts.small);
        const float cx = std::min(gx, rect.x + rect.width - 0.5f * fonts.small - half);
        canvas->Text(cx, b.ay + b.ah + 1.15f * fonts.small, label, FontFace::kRegular, fonts.small,
                     kMutedInk, Align::kCenter);
      }
    }
    if (b.x_labels) {
      canvas->Text(b.ax + b.aw, b.ay + b.ah + 2.3f * fonts.small, "time (s)", FontFace::kRegular,
                   fonts.small, kMutedInk, Align::kRight);
    }
    canvas->FillRect(b.ax, b.ay, b.aw, 1, kFrame);
    canvas->FillRect(b.ax, b.ay + b.ah - 1, b.aw, 1, kFrame);
    canvas->FillRect(b.ax, b.ay, 1, b.ah, kFrame);
    canvas->FillRect(b.ax + b.aw - 1, b.ay, 1, b.ah, kFrame);
  }
}

void TracePanel::DrawTraces(Canvas* canvas, const PixelRect& rect, double t_from, double t_to,
                            const FontSizes& fonts) const {
  double t0, t1;
  TimeAxis(t_to, &t0, &t1);
  const std::vector<Box> boxes = Layout(canvas, rect, fonts);
  size_t trace_index = 0;
  for (size_t p = 0; p < plots_.size(); ++p) trace_index += plots_[p].traces.size();
  if (t_from < 0 || dash_phase_.size() != trace_index) dash_phase_.assign(trace_index, 0.0f);
  trace_index = 0;
  for (size_t p = 0; p < boxes.size(); ++p) {
    const Plot& plot = plots_[p];
    const Box& b = boxes[p];
    if (b.aw < 10 || b.ah < 10) {
      trace_index += plot.traces.size();
      continue;
    }
    const auto px = [&](double tt) {
      return static_cast<float>(b.ax + (tt - t0) / (t1 - t0) * b.aw);
    };
    const auto py = [&](double v) {
      return static_cast<float>(b.ay + b.ah - (v - plot.y_min) / (plot.y_max - plot.y_min) * b.ah);
    };
    const float clip_lo = b.ay - 2, clip_hi = b.ay + b.ah + 2;
    // Per pixel column the first, lowest, highest and last sample: a dense recording costs a
    // few points per column and keeps its envelope.
    for (const Trace& tr : plot.traces) {
      float* phase = &dash_phase_[trace_index++];
      const auto& time = tr.rec->time;
      const double from = std::max(t_from, t0);
      size_t begin = std::upper_bound(time.begin(), time.end(), from + 1e-12) - time.begin();
      if (t_from < t0) {
        begin = std::lower_bound(time.begin(), time.end(), t0 - 1e-12) - time.begin();
      } else if (begin > 0) {
        --begin;  // join to the last sample already drawn
      }
      const size_t end = std::upper_bound(time.begin(), time.end(), t_to + 1e-12) - time.begin();
      if (end <= begin + (t_from < t0 ? 0 : 1)) continue;
      points_.clear();
      int column = INT32_MIN;
      float first_y = 0, min_y = 0, max_y = 0, last_y = 0, col_x = 0, last_x = 0;
      size_t min_i = 0, max_i = 0;
      bool single = true;
      // Appends a point unless it repeats the previous one.
      const auto push = [&](float px_x, float px_y) {
        const size_t n = points_.size();
        if (n >= 2 && points_[n - 2] == px_x && points_[n - 1] == px_y) return;
        points_.insert(points_.end(), {px_x, px_y});
      };
      const auto flush = [&] {
        if (column == INT32_MIN) return;
        // One sample: its own position; several: first, extremes in order at the first
        // sample's x (the envelope of a dense trace), then the last at its own x. The last
        // keeps its x so that a constant run within one column still spans it: drawn frame by
        // frame (DrawTraces over a short (t_from, t_to]), a flat reference falls into one
        // column per call, and collapsed to one point it would never be drawn.
        if (single) {
          push(col_x, first_y);
        } else {
          push(col_x, first_y);
          if (min_i < max_i) {
            push(col_x, min_y);
            push(col_x, max_y);
          } else if (max_i < min_i) {
            push(col_x, max_y);
            push(col_x, min_y);
          }
          push(last_x, last_y);
        }
        column = INT32_MIN;
      };
      const auto draw = [&] {
        flush();
        if (points_.size() >= 4) {
          canvas->Polyline(points_.data(), static_cast<int>(points_.size() / 2), tr.width, tr.color,
                           tr.dash, phase);
        }
        points_.clear();
      };
      for (size_t i = begin; i < end; ++i) {
        const double v = TraceValue(*tr.rec, tr.trace, i);
        if (!std::isfinite(v)) {
          draw();
          continue;
        }
        const float fx = px(time[i]);
        const float fy = std::clamp(py(v), clip_lo, clip_hi);
        const int c = static_cast<int>(std::floor(fx));
        if (c != column) {
          flush();
          column = c;
          col_x = last_x = fx;
          first_y = min_y = max_y = last_y = fy;
          min_i = max_i = i;
          single = true;
        } else {
          single = false;
          last_x = fx;
          last_y = fy;
          if (fy < min_y) {
            min_y = fy;
            min_i = i;
          }
          if (fy > max_y) {
            max_y = fy;
            max_i = i;
          }
        }
      }
      draw();
    }
  }
}

void TracePanel::DrawDynamic(Canvas* canvas, const PixelRect& rect, double t,
                             const FontSizes& fonts) const {
  double t0, t1;
  TimeAxis(t, &t0, &t1);
  const std::vector<Box> boxes = Layout(canvas, rect, fonts);
  for (size_t p = 0; p < boxes.size(); ++p) {
    const Plot& plot = plots_[p];
    const Box& b = boxes[p];
    // Legend: swatch, label and the value at the last sample at or before t.
    const int decimals =
        std::max(0, static_cast<int>(-std::floor(std::log10(plot.y_step) + 1e-9)) + 1);
    float lx = b.x;
    for (const Trace& tr : plot.traces) {
      const auto& time = tr.rec->time;
      const size_t end = std::upper_bound(time.begin(), time.end(), t + 1e-12) - time.begin();
      const double value = end > 0 ? TraceValue(*tr.rec, tr.trace, end - 1) : NAN;
      std::string text = tr.label + " ";
      if (std::isfinite(value)) {
        std::string v = fmt::format("{:.{}f}", value, decimals);
        if (std::stod(v) == 0) v = fmt::format("{:.{}f}", 0.0, decimals);
        text += v;
      } else {
        text += "-";
      }
      const float sw = 1.2f * fonts.small;
      const float tw = canvas->TextWidth(text, FontFace::kRegular, fonts.small);
      if (lx + sw + tw > b.x + b.w && lx > b.x) break;  // no room: the traces still show it
      const float sy = b.legend_y - 0.33f * fonts.small;
      if (tr.dash > 0) {
        const float pts[4] = {lx, sy, lx + sw, sy};
        canvas->Polyline(pts, 2, tr.width, tr.color, 0.4f * sw);
      } else {
        canvas->Line(lx, sy, lx + sw, sy, tr.width + 0.5f, tr.color);
      }
      lx += sw + 0.35f * fonts.small;
      lx += canvas->Text(lx, b.legend_y, text, FontFace::kRegular, fonts.small, kMutedInk);
      lx += 0.9f * fonts.small;
    }
    if (b.aw < 10 || b.ah < 10) continue;
    const auto px = [&](double tt) {
      return static_cast<float>(b.ax + (tt - t0) / (t1 - t0) * b.aw);
    };
    const auto py = [&](double v) {
      return static_cast<float>(b.ay + b.ah - (v - plot.y_min) / (plot.y_max - plot.y_min) * b.ah);
    };
    if (t >= t0 && t <= t1) canvas->Line(px(t), b.ay + 1, px(t), b.ay + b.ah - 1, 1, kCursor);
    for (const Trace& tr : plot.traces) {
      if (tr.dash > 0) continue;
      const auto& time = tr.rec->time;
      const size_t end = std::upper_bound(time.begin(), time.end(), t + 1e-12) - time.begin();
      if (end == 0 || time[end - 1] < t0) continue;
      const double v = TraceValue(*tr.rec, tr.trace, end - 1);
      if (!std::isfinite(v)) continue;
      const float y = std::clamp(py(v), b.ay, b.ay + b.ah);
      canvas->Disc(px(time[end - 1]), y, tr.width + 1.2f, tr.color);
    }
  }
}

void DrawCaption(Canvas* canvas, const PixelRect& rect, const CaptionInfo& info, double t,
                 const FontSizes& fonts) {
  std::string line2;
  if (!info.model.empty()) line2 += info.model;
  if (!info.engine.empty()) line2 += (line2.empty() ? "" : " \u00b7 ") + info.engine;
  line2 += fmt::format("{}t = {:.3f} s", line2.empty() ? "" : " \u00b7 ", t);
  if (std::abs(info.speed - 1) > 1e-12) {
    line2 += fmt::format(" \u00b7 {:g}\u00d7 speed", info.speed);
  }
  const float pad = std::round(0.55f * fonts.normal);
  const float w1 = canvas->TextWidth(info.scenario, FontFace::kBold, fonts.large);
  const float w2 = canvas->TextWidth(line2, FontFace::kRegular, fonts.normal);
  // Width fixed by a worst-case time so the plate does not breathe as digits change.
  const float w2max =
      std::max(w2, canvas->TextWidth(line2 + "00", FontFace::kRegular, fonts.normal));
  const float bw = std::max(w1, w2max) + 2 * pad;
  const float bh = fonts.large + fonts.normal + 2.4f * pad;
  const float bx = rect.x + pad, by = rect.y + pad;
  canvas->FillRect(bx, by, bw, bh, Rgba{1, 1, 1, 0.78f});
  canvas->Text(bx + pad, by + pad + 0.95f * fonts.large, info.scenario, FontFace::kBold,
               fonts.large, kInk);
  canvas->Text(bx + pad, by + pad + fonts.large + 0.55f * pad + 0.95f * fonts.normal, line2,
               FontFace::kRegular, fonts.normal, kMutedInk);
}

}  // namespace lb
