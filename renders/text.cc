#include "renders/text.h"

#include <fontconfig/fontconfig.h>
#include <ft2build.h>
#include FT_FREETYPE_H
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <mutex>

namespace lb {
namespace {

// Code points the overlay uses besides printable ASCII.
constexpr char32_t kExtra[] = {0x00B7, 0x00D7, 0x2212, 0x00B0, 0x00B5, 0x0394, 0x03B8,
                               0x03C9, 0x00B2, 0x2013, 0x2014, 0x2026, 0x2192, 0x03C4};

uint64_t Key(FontFace face, int size, char32_t c) {
  return (static_cast<uint64_t>(face) << 40) | (static_cast<uint64_t>(size) << 24) | c;
}

// The font files of `patterns`, each "" when nothing matches (all "" when fontconfig cannot
// load its configuration). The lookup uses a configuration of its own, destroyed before
// returning, instead of fontconfig's process-wide default (FcInit): the bench then holds no
// fontconfig memory after Build, and never has to call FcFini, which would pull the default
// configuration from under the other fontconfig users of the process (cairo and pango in the
// PLplot driver). Loading reads fontconfig's caches: about 10 ms of CPU, once per atlas.
// Serialised: fontconfig's configuration loading is not documented as thread-safe.
std::vector<std::string> FindFontFiles(const std::vector<const char*>& patterns) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  std::vector<std::string> files(patterns.size());
  FcConfig* config = FcInitLoadConfigAndFonts();
  if (!config) return files;
  for (size_t i = 0; i < patterns.size(); ++i) {
    FcPattern* pattern = FcNameParse(reinterpret_cast<const FcChar8*>(patterns[i]));
    if (!pattern) continue;
    FcConfigSubstitute(config, pattern, FcMatchPattern);
    FcDefaultSubstitute(pattern);
    FcResult result = FcResultNoMatch;
    FcPattern* match = FcFontMatch(config, pattern, &result);
    if (match) {
      FcChar8* path = nullptr;
      if (FcPatternGetString(match, FC_FILE, 0, &path) == FcResultMatch && path) {
        files[i] = reinterpret_cast<const char*>(path);
      }
      FcPatternDestroy(match);
    }
    FcPatternDestroy(pattern);
  }
  FcConfigDestroy(config);
  return files;
}

struct Bitmap {
  int width, height, left, top;
  float advance;
  std::vector<uint8_t> pixels;
};

}  // namespace

char32_t NextCodepoint(const std::string& s, size_t* i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(*i);
  int extra = 0;
  char32_t cp = 0;
  if (c < 0x80) {
    ++*i;
    return c;
  } else if ((c & 0xE0) == 0xC0) {
    extra = 1;
    cp = c & 0x1F;
  } else if ((c & 0xF0) == 0xE0) {
    extra = 2;
    cp = c & 0x0F;
  } else if ((c & 0xF8) == 0xF0) {
    extra = 3;
    cp = c & 0x07;
  } else {
    ++*i;
    return 0xFFFD;
  }
  if (*i + extra >= s.size()) {
    *i = s.size();
    return 0xFFFD;
  }
  for (int k = 1; k <= extra; ++k) {
    if ((b(*i + k) & 0xC0) != 0x80) {
      *i += k;
      return 0xFFFD;
    }
    cp = (cp << 6) | (b(*i + k) & 0x3F);
  }
  *i += extra + 1;
  return cp;
}

std::unique_ptr<FontAtlas> FontAtlas::Build(const std::vector<int>& sizes, std::string* why) {
  const std::vector<std::string> files =
      FindFontFiles({"DejaVu Sans:style=Book", "DejaVu Sans:style=Bold"});
  if (files[0].empty()) {
    if (why) *why = "fontconfig found no sans-serif font (install fonts-dejavu-core)";
    return nullptr;
  }
  FT_Library library = nullptr;
  if (FT_Init_FreeType(&library) != 0) {
    if (why) *why = "FreeType did not initialise";
    return nullptr;
  }
  auto atlas = std::make_unique<FontAtlas>();
  std::vector<std::pair<uint64_t, Bitmap>> bitmaps;
  std::vector<char32_t> codepoints;
  for (char32_t c = 32; c < 127; ++c) codepoints.push_back(c);
  codepoints.insert(codepoints.end(), std::begin(kExtra), std::end(kExtra));
  for (int f = 0; f < 2; ++f) {
    const std::string& file = files[f].empty() ? files[0] : files[f];
    FT_Face face = nullptr;
    if (FT_New_Face(library, file.c_str(), 0, &face) != 0) {
      FT_Done_FreeType(library);
      if (why) *why = fmt::format("FreeType cannot open {}", file);
      return nullptr;
    }
    atlas->files_ += (f ? ", " : "") + file;
    for (int size : sizes) {
      FT_Set_Pixel_Sizes(face, 0, size);
      atlas->metrics_[size] = {static_cast<float>(face->size->metrics.ascender) / 64.0f,
                               static_cast<float>(face->size->metrics.descender) / 64.0f};
      for (char32_t c : codepoints) {
        if (FT_Load_Char(face, c, FT_LOAD_RENDER | FT_LOAD_TARGET_LIGHT) != 0) continue;
        const FT_GlyphSlot g = face->glyph;
        Bitmap bm{static_cast<int>(g->bitmap.width),
                  static_cast<int>(g->bitmap.rows),
                  g->bitmap_left,
                  g->bitmap_top,
                  static_cast<float>(g->advance.x) / 64.0f,
                  {}};
        bm.pixels.resize(static_cast<size_t>(bm.width) * bm.height);
        for (int y = 0; y < bm.height; ++y) {
          std::copy_n(g->bitmap.buffer + y * g->bitmap.pitch, bm.width,
                      bm.pixels.data() + y * bm.width);
        }
        bitmaps.emplace_back(Key(static_cast<FontFace>(f), size, c), std::move(bm));
      }
    }
    FT_Done_Face(face);
  }
  FT_Done_FreeType(library);

  // Shelf packing into a 1024-wide atlas, one pixel of padding around each glyph.
  constexpr int kWidth = 1024;
  int x = 1, y = 1, shelf = 0;
  for (auto& [key, bm] : bitmaps) {
    if (x + bm.width + 1 > kWidth) {
      x = 1;
      y += shelf + 1;
      shelf = 0;
    }
    Glyph glyph{x, y, bm.width, bm.height, bm.left, bm.top, bm.advance};
    atlas->glyphs_[key] = glyph;
    x += bm.width + 1;
    shelf = std::max(shelf, bm.height);
  }
  atlas->width_ = kWidth;
  atlas->height_ = 1;
  while (atlas->height_ < y + shelf + 1) atlas->height_ *= 2;
  atlas->bitmap_.assign(static_cast<size_t>(atlas->width_) * atlas->height_, 0);
  for (const auto& [key, bm] : bitmaps) {
    const Glyph& g = atlas->glyphs_[key];
    for (int row = 0; row < bm.height; ++row) {
      std::copy_n(bm.pixels.data() + row * bm.width, bm.width,
                  atlas->bitmap_.data() + (g.y + row) * atlas->width_ + g.x);
    }
  }
  return atlas;
}

const Glyph* FontAtlas::Find(FontFace face, int size, char32_t c) const {
  auto it = glyphs_.find(Key(face, size, c));
  if (it == glyphs_.end()) it = glyphs_.find(Key(face, size, U'?'));
  return it == glyphs_.end() ? nullptr : &it->second;
}

float FontAtlas::Width(FontFace face, int size, const std::string& utf8) const {
  float w = 0;
  for (size_t i = 0; i < utf8.size();) {
    const Glyph* g = Find(face, size, NextCodepoint(utf8, &i));
    if (g) w += g->advance;
  }
  return w;
}

float FontAtlas::ascender(int size) const {
  auto it = metrics_.find(size);
  return it == metrics_.end() ? 0.8f * size : it->second.first;
}

float FontAtlas::descender(int size) const {
  auto it = metrics_.find(size);
  return it == metrics_.end() ? -0.2f * size : it->second.second;
}

}  // namespace lb
