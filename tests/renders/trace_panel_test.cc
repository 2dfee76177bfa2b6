/// The video's trace panel drawn as a frame composer draws it: traces over
/// (t_from, t_to] per frame onto a cached layer. A reference that is constant
/// after a step must show as a dashed line over the whole run, as when the
/// panel is drawn in one call.

#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "bench/record/recorder.h"
#include "renders/canvas.h"
#include "renders/gl_context.h"
#include "renders/image.h"
#include "renders/overlay.h"
#include "renders/signal_groups.h"
#include "tests/renders/render_test_util.h"

namespace lb {
namespace {

constexpr int kWidth = 480, kHeight = 360;

// A step reference (-1.57 rad, then -0.52 rad from 0.2 s) over 3 s at 1 kHz,
// alone in its group, on a time axis to 20 s (a run that stopped early): about
// 0.1 px per 5 ms frame.
Recording StepReference() {
  Recording rec;
  Channel reference;
  reference.name = "r/joint1/angle";
  reference.unit = "rad";
  rec.channels = {reference};
  rec.columns.resize(1);
  for (int i = 0; i <= 3000; ++i) {
    const double t = 1e-3 * i;
    rec.time.push_back(t);
    rec.columns[0].push_back(t < 0.2 ? -1.57 : -0.52);
  }
  return rec;
}

// The ink the traces add to `background` (the static layer alone): the summed
// darkening of the red channel, which anti-aliasing spreads over pixels but
// does not change.
double TraceInk(const Image &img, const Image &background) {
  double ink = 0;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) ink += background.Pixel(x, y)[0] - img.Pixel(x, y)[0];
  }
  return ink / 255;
}

// Columns holding reference ink in rows [y0, y1).
int InkedColumns(const Image &img, int y0, int y1) {
  int n = 0;
  for (int x = 0; x < img.width; ++x) {
    bool ink = false;
    for (int y = y0; y < y1 && !ink; ++y) {
      const uint8_t *p = img.Pixel(x, y);
      ink = p[0] < 160 && p[1] < 160 && p[2] < 170;
    }
    n += ink;
  }
  return n;
}

TEST_CASE("A flat reference drawn frame by frame is a dashed line like the one drawn at once",
          "[renders][overlay][gl]") {
  auto gl = test::GlOrSkip();
  if (!gl) return;
  const Recording rec = StepReference();
  const SignalGroup group{"joint1_angle",
                          "joint1 angle",
                          "rad",
                          {GroupTrace{0, -1, "reference", TraceRole::kReference}}};
  const TracePanel panel({PanelSource{&rec, ""}}, {group}, 20.0);
  const PixelRect rect{0, 0, kWidth, kHeight};
  const FontSizes fonts = FontSizesFor(kHeight);
  Canvas canvas(nullptr);

  // The static layer alone (backgrounds, grid, frame).
  RenderTarget bare(kWidth, kHeight, 0);
  canvas.Begin(kWidth, kHeight);
  panel.DrawStatic(&canvas, rect, fonts);
  canvas.Flush(&bare);
  Image background;
  bare.ReadRgba(&background);

  // At once: the static layer, then every trace up to 3 s.
  RenderTarget once(kWidth, kHeight, 0);
  canvas.Begin(kWidth, kHeight);
  panel.DrawStatic(&canvas, rect, fonts);
  canvas.Flush(&once);
  canvas.Begin(kWidth, kHeight);
  panel.DrawTraces(&canvas, rect, -1, 3.0, fonts);
  canvas.Flush(&once);
  Image whole;
  once.ReadRgba(&whole);

  // As the composer does: 600 frames of 5 ms onto the same layer.
  RenderTarget frames(kWidth, kHeight, 0);
  canvas.Begin(kWidth, kHeight);
  panel.DrawStatic(&canvas, rect, fonts);
  canvas.Flush(&frames);
  double drawn = -1;
  for (int k = 0; k <= 600; ++k) {
    const double t = 0.005 * k;
    canvas.Begin(kWidth, kHeight);
    panel.DrawTraces(&canvas, rect, drawn, t, fonts);
    canvas.Flush(&frames);
    drawn = t;
  }
  Image pieces;
  frames.ReadRgba(&pieces);

  const double whole_ink = TraceInk(whole, background);
  const double pieces_ink = TraceInk(pieces, background);
  INFO("trace ink (px): at once " << whole_ink << ", frame by frame " << pieces_ink);
  REQUIRE(whole_ink > 50);
  // The flat part after the step is ~2.8 s of 20 s of the axis: ~60 columns,
  // dashes 7 px on, 4.9 px off. Frame by frame it must hold as much ink as at
  // once (not just the step's dash).
  CHECK(pieces_ink >= 0.8 * whole_ink);
  CHECK(pieces_ink <= 1.25 * whole_ink);
  // The rows of the flat part: find the inked row band of the one-call drawing,
  // then the columns inked there in both pictures (dashes cover ~59 % of the
  // ~60 columns).
  int top = -1, bottom = -1, best = 0;
  for (int y = 0; y < kHeight; ++y) {
    const int c = InkedColumns(whole, y, y + 1);
    if (c > best) {
      best = c;
      top = y;
    }
  }
  bottom = top + 1;
  while (top > 0 && InkedColumns(whole, top - 1, top) > best / 2) --top;
  while (bottom < kHeight && InkedColumns(whole, bottom, bottom + 1) > best / 2) ++bottom;
  const int whole_columns = InkedColumns(whole, top, bottom);
  const int pieces_columns = InkedColumns(pieces, top, bottom);
  INFO("flat part rows [" << top << ", " << bottom << "): columns at once " << whole_columns
                          << ", frame by frame " << pieces_columns);
  CHECK(whole_columns >= 25);
  CHECK(pieces_columns >= 0.8 * whole_columns);
}

}  // namespace
}  // namespace lb
