// Charts and heat maps as PNG (io/plot.hpp): an anti-aliased RGB canvas (coverage
// masks, so overlapping parts of one stroke are not blended twice), text from
// stb_easy_font's quads, "nice" axis ticks, legends, and the layouts of a chart and
// of a floor-plan heat map.
#include "io/plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "io/text_scanner.hpp"

// stb's headers are C written for warnings other than ours; their functions are
// static here (STB_IMAGE_WRITE_STATIC; stb_easy_font is always static), so this copy
// cannot clash with systems/render/image.cpp's at link time.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-function"
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#include <stb/stb_easy_font.h>
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace simhuman::io {

namespace {

constexpr int max_image_side = 8192;
constexpr int min_chart_width = 240, min_chart_height = 180;

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument(what); }

// Built by append: GCC 12 at -O3 sees a false overlap (-Wrestrict) in "'" + s + "'".
std::string in_quotes(std::string_view s) {
  std::string q;
  q.reserve(s.size() + 2);
  q.push_back('\'');
  q.append(s);
  q.push_back('\'');
  return q;
}

TextStyle style(Colour c, double scale, Align h, Align v, bool vertical = false) {
  TextStyle t;
  t.colour = c;
  t.scale = scale;
  t.h = h;
  t.v = v;
  t.vertical = vertical;
  return t;
}

// ---- Colours ----

Colour lerp(Colour a, Colour b, double t) {
  auto ch = [t](std::uint8_t x, std::uint8_t y) {
    return static_cast<std::uint8_t>(std::lround(x + (static_cast<double>(y) - x) * t));
  };
  return {ch(a.r, b.r), ch(a.g, b.g), ch(a.b, b.b)};
}

// ---- Text ----

// stb_easy_font's metrics, in its units (1 unit = 1 px at scale 1).
constexpr double font_cap = 7;           // capital height
constexpr double font_descent = 9;       // to the bottom of g, p, y
constexpr double font_line = 12;         // line pitch
constexpr int font_quad_bytes = 64;      // 4 vertices of 16 bytes
constexpr int font_quads_per_char = 11;  // the most any glyph uses

// Spellings for the non-ASCII signs a report's labels are likely to hold.
const char* ascii_for(char32_t cp) {
  switch (cp) {
    case 0xA0:
      return " ";
    case 0xB0:
      return "deg";
    case 0xB2:
      return "^2";
    case 0xB3:
      return "^3";
    case 0xB5:
    case 0x3BC:
      return "u";
    case 0xB7:
    case 0x22C5:
      return "*";
    case 0xD7:
      return "x";
    case 0x3C1:
      return "rho";
    case 0x394:
      return "Delta";
    case 0x2013:
    case 0x2014:
    case 0x2212:
      return "-";
    case 0x2018:
    case 0x2019:
      return "'";
    case 0x201C:
    case 0x201D:
      return "\"";
    case 0x2264:
      return "<=";
    case 0x2265:
      return ">=";
    default:
      return "?";
  }
}

// The text as stb_easy_font can draw it: printable ASCII and newlines only (its
// tables cover 32..126; anything else would index past them).
std::string ascii_text(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      out.push_back(c == '\n' || (c >= 32 && c < 127) ? static_cast<char>(c) : c == '\t' ? ' ' : '?');
      ++i;
      continue;
    }
    const std::size_t len = c >= 0xF0 ? 4 : c >= 0xE0 ? 3 : c >= 0xC0 ? 2 : 1;
    char32_t cp = len == 4 ? c & 0x07u : len == 3 ? c & 0x0Fu : c & 0x1Fu;
    bool valid = len > 1 && i + len <= s.size();
    for (std::size_t k = 1; valid && k < len; ++k) {
      const auto cc = static_cast<unsigned char>(s[i + k]);
      valid = (cc & 0xC0u) == 0x80u;
      cp = (cp << 6) | (cc & 0x3Fu);
    }
    out += valid ? ascii_for(cp) : "?";
    i += valid ? len : 1;
  }
  return out;
}

struct TextBlock {
  std::string text;  // ascii_text()
  double width = 0;  // units
  int lines = 1;
};

TextBlock layout_text(std::string_view s) {
  TextBlock b{ascii_text(s)};
  double line = 0;
  for (char c : b.text) {
    if (c == '\n') {
      ++b.lines;
      line = 0;
    } else {
      line += stb_easy_font_charinfo[c - 32].advance & 15;
    }
    // The advance after a line's last glyph is spacing, not ink: leave one unit off.
    b.width = std::max(b.width, line - 1);
  }
  return b;
}

double block_height(int lines) { return (lines - 1) * font_line + font_descent; }

// The quads of the text in font units, top-left of the first line at (0, 0).
std::vector<PixelRect> text_quads(const TextBlock& b) {
  std::string buf = b.text;  // stb_easy_font_print wants a mutable char*
  std::vector<char> vbuf((buf.size() + 1) * font_quads_per_char * font_quad_bytes);
  const int n = stb_easy_font_print(0, 0, buf.data(), nullptr, vbuf.data(), static_cast<int>(vbuf.size()));
  std::vector<PixelRect> quads;
  quads.reserve(static_cast<std::size_t>(std::max(n, 0)));
  for (int q = 0; q < n; ++q) {
    // Vertices 0 and 2 of each quad are opposite corners.
    std::array<float, 2> v0{}, v2{};
    std::memcpy(v0.data(), vbuf.data() + static_cast<std::ptrdiff_t>(q) * font_quad_bytes, sizeof v0);
    std::memcpy(v2.data(), vbuf.data() + static_cast<std::ptrdiff_t>(q) * font_quad_bytes + 32, sizeof v2);
    quads.push_back({v0[0], v0[1], v2[0], v2[1]});
  }
  return quads;
}

// ---- Coverage masks ----

// Per-pixel coverage over a box of the canvas, kept as the maximum of what is added,
// then painted once: the segments of one polyline meet without darker joints.
class Mask {
 public:
  Mask(const Canvas& canvas, double x0, double y0, double x1, double y1) {
    // The box in whole pixels, inside the clip; NaN or far-off bounds give an empty box.
    const Canvas::ClipBox c = canvas.clip_box();
    auto whole = [](double v, int lo, int hi) { return v > lo ? (v < hi ? static_cast<int>(v) : hi) : lo; };
    x0_ = whole(std::floor(x0), c.x0, c.x1);
    y0_ = whole(std::floor(y0), c.y0, c.y1);
    w_ = whole(std::ceil(x1), c.x0, c.x1) - x0_;
    h_ = whole(std::ceil(y1), c.y0, c.y1) - y0_;
    if (w_ <= 0 || h_ <= 0 || std::isnan(x0) || std::isnan(y0)) w_ = h_ = 0;
    a_.assign(static_cast<std::size_t>(w_) * static_cast<std::size_t>(h_), 0.0f);
  }

  bool empty() const { return w_ == 0 || h_ == 0; }

  void rect(PixelRect r) {
    const int i0 = index_in(std::floor(r.x0) - x0_, w_), i1 = index_in(std::ceil(r.x1) - x0_, w_);
    const int j0 = index_in(std::floor(r.y0) - y0_, h_), j1 = index_in(std::ceil(r.y1) - y0_, h_);
    for (int j = j0; j < j1; ++j) {
      const double y = y0_ + j;
      const double cy = std::min(y + 1, r.y1) - std::max(y, r.y0);
      for (int i = i0; i < i1; ++i) {
        const double x = x0_ + i;
        put(i, j, cy * (std::min(x + 1, r.x1) - std::max(x, r.x0)));
      }
    }
  }

  // A capsule: every pixel whose centre lies within half_width of segment a..b,
  // with a one-pixel ramp at the edge.
  void segment(PixelPoint a, PixelPoint b, double half_width) {
    const double reach = half_width + 1;
    if (!clip_segment(a, b, reach)) return;
    const int i0 = index_in(std::floor(std::min(a.x, b.x) - reach) - x0_, w_);
    const int i1 = index_in(std::ceil(std::max(a.x, b.x) + reach) - x0_, w_);
    const int j0 = index_in(std::floor(std::min(a.y, b.y) - reach) - y0_, h_);
    const int j1 = index_in(std::ceil(std::max(a.y, b.y) + reach) - y0_, h_);
    const double dx = b.x - a.x, dy = b.y - a.y, len2 = dx * dx + dy * dy;
    for (int j = j0; j < j1; ++j) {
      const double py = y0_ + j + 0.5 - a.y;
      for (int i = i0; i < i1; ++i) {
        const double px = x0_ + i + 0.5 - a.x;
        const double t = len2 > 0 ? std::clamp((px * dx + py * dy) / len2, 0.0, 1.0) : 0.0;
        const double d = std::hypot(px - t * dx, py - t * dy);
        put(i, j, half_width + 0.5 - d);
      }
    }
  }

  void disc(PixelPoint c, double r) { segment(c, c, r); }

  void paint(Canvas& canvas, Colour colour, double opacity = 1) const {
    for (int j = 0; j < h_; ++j)
      for (int i = 0; i < w_; ++i) {
        const float a = a_[index(i, j)];
        if (a > 0) canvas.blend(x0_ + i, y0_ + j, colour, a * opacity);
      }
  }

 private:
  // A pixel offset clamped to 0..n (any double, however far off, converts safely).
  static int index_in(double v, int n) { return v > 0 ? static_cast<int>(std::min(v, 1.0 * n)) : 0; }
  std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * w_ + i; }
  void put(int i, int j, double a) {
    float& m = a_[index(i, j)];
    m = std::max(m, static_cast<float>(std::clamp(a, 0.0, 1.0)));
  }

  // Cuts a..b to the mask's box grown by `margin` (Liang-Barsky), so points far off
  // the image (data outside a set axis range) cost nothing and stay finite.
  bool clip_segment(PixelPoint& a, PixelPoint& b, double margin) const {
    const double lo_x = x0_ - margin, hi_x = x0_ + w_ + margin;
    const double lo_y = y0_ - margin, hi_y = y0_ + h_ + margin;
    const double dx = b.x - a.x, dy = b.y - a.y;
    double t0 = 0, t1 = 1;
    const std::array<std::pair<double, double>, 4> edges{
        {{-dx, a.x - lo_x}, {dx, hi_x - a.x}, {-dy, a.y - lo_y}, {dy, hi_y - a.y}}};
    for (const auto& [p, q] : edges) {
      if (p == 0) {
        if (q < 0) return false;
      } else {
        const double t = q / p;
        if (p < 0)
          t0 = std::max(t0, t);
        else
          t1 = std::min(t1, t);
        if (t0 > t1) return false;
      }
    }
    const PixelPoint a0 = a;
    a = {a0.x + t0 * dx, a0.y + t0 * dy};
    b = {a0.x + t1 * dx, a0.y + t1 * dy};
    return true;
  }

  int x0_ = 0, y0_ = 0, w_ = 0, h_ = 0;
  std::vector<float> a_;
};

// ---- Ticks ----

// The smallest 1, 2 or 5 x 10^k at least `raw` (> 0).
double nice_step(double raw) {
  const double e = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / e;
  return (f <= 1 + 1e-9 ? 1 : f <= 2 + 1e-9 ? 2 : f <= 5 + 1e-9 ? 5 : 10) * e;
}

std::string tick_label(double v, double step) {
  const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 12);
  if (std::abs(v) < step * 1e-6) v = 0;  // no "-0"
  std::array<char, 64> buf{};
  if (decimals > 6 || std::abs(v) >= 1e9)
    std::snprintf(buf.data(), buf.size(), "%.4g", v);
  else
    std::snprintf(buf.data(), buf.size(), "%.*f", decimals, v);
  return buf.data();
}

struct Axis {
  double lo = 0, hi = 1;
  std::vector<double> ticks;
  std::vector<std::string> labels;
  double step = 1;
};

// A range where lo < hi: a flat range is widened around its value.
std::pair<double, double> widen(double lo, double hi) {
  if (hi - lo > 1e-12 * std::max({1.0, std::abs(lo), std::abs(hi)})) return {lo, hi};
  const double d = lo == 0 ? 1 : std::abs(lo) * 0.1;
  return {lo - d, hi + d};
}

// Ticks every `step` (a nice number, at least min_step) so that they fall about
// target_px apart over length_px, and so that `fits` (labels, pixels between ticks)
// holds. round_lo / round_hi move that end of the range out to a tick, or a little
// past the data where that tick is at the data.
template <class Fits>
Axis make_axis(double lo, double hi, bool round_lo, bool round_hi, double length_px, double target_px, Fits&& fits,
               double min_step = 0) {
  Axis ax;
  double step = std::max(min_step, nice_step((hi - lo) * target_px / std::max(length_px, 1.0)));
  for (int tries = 0;; ++tries) {
    ax.step = step;
    ax.lo = round_lo ? std::floor(lo / step + 1e-9) * step : lo;
    ax.hi = round_hi ? std::ceil(hi / step - 1e-9) * step : hi;
    // Data that ends on (or just short of) the rounded end would lie on the frame:
    // leave it a small margin there instead.
    const double margin = 0.025 * (ax.hi - ax.lo);
    if (round_lo && lo - ax.lo < margin) ax.lo = lo - margin;
    if (round_hi && ax.hi - hi < margin) ax.hi = hi + margin;
    ax.ticks.clear();
    ax.labels.clear();
    const double k0 = std::ceil(ax.lo / step - 1e-9), k1 = std::floor(ax.hi / step + 1e-9);
    for (double k = k0; k <= k1 && ax.ticks.size() < 200; ++k) {
      ax.ticks.push_back(k * step);
      ax.labels.push_back(tick_label(k * step, step));
    }
    if (tries >= 8 || fits(ax.labels, step / (ax.hi - ax.lo) * length_px)) return ax;
    step = nice_step(step * 1.5);  // the next nice number up
  }
}

void check_limit(const std::optional<double>& v, const char* what) {
  if (v && !std::isfinite(*v)) invalid(std::string(what) + " is not finite");
}

// The range an axis shows: set limits as given, the others from the data.
std::pair<double, double> axis_range(double data_lo, double data_hi, const std::optional<double>& set_lo,
                                     const std::optional<double>& set_hi, const char* what) {
  double lo = 0, hi = 1;
  std::tie(lo, hi) = widen(data_lo, data_hi);
  if (set_lo) lo = *set_lo;
  if (set_hi) hi = *set_hi;
  const auto shown = [&] { return " [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"; };
  if (set_lo && set_hi && !(lo < hi))
    invalid(std::string(what) + " range" + shown() + " is empty: the minimum must be less than the maximum");
  // Beyond this, spans and tick steps could overflow.
  if (!(std::max(std::abs(lo), std::abs(hi)) <= 1e300))
    invalid(std::string(what) + " range reaches beyond +-1e300: too wide to draw");
  if (!(hi - lo > 1e-12 * std::max({1.0, std::abs(lo), std::abs(hi)}))) {
    if (set_lo && set_hi) invalid(std::string(what) + " range" + shown() + " is too narrow for the size of its values");
    // One limit set at or beyond all the data: the other end a little way off.
    const double d = std::max(1.0, std::abs(set_lo ? lo : hi) * 0.1);
    if (set_lo)
      hi = lo + d;
    else
      lo = hi - d;
  }
  return {lo, hi};
}

// ---- Layout pieces shared by the chart and the heat map ----

// Sizes that grow with the image, so a larger image is not a smaller-looking chart.
struct Metrics {
  double s;        // text scale of labels and ticks
  double title_s;  // text scale of the title
  double pad;      // outer padding, px
  double gap;      // between a tick label and its tick or axis label, px
  double tick;     // tick length, px
};

Metrics metrics(int width, int height) {
  const double s = std::max(1.0, std::round(std::min(width, height) / 350.0));
  return {s, s + 1, 8 * s, 3 * s, 3 * s};
}

// A title too wide for the image at its size is drawn at the labels' size.
double title_scale(std::string_view title, int width, const Metrics& m) {
  return text_size(title, m.title_s).x <= width - 2 * m.pad ? m.title_s : m.s;
}

double widest(const std::vector<std::string>& labels, double scale) {
  double w = 0;
  for (const std::string& l : labels) w = std::max(w, text_size(l, scale).x);
  return w;
}

constexpr Colour ink{30, 30, 30};
constexpr Colour frame_colour{60, 60, 60};
constexpr Colour grid_colour{228, 228, 228};

// Ticks and labels under a horizontal edge at y from x = to_px(value).
template <class ToPx>
void bottom_ticks(Canvas& c, const Axis& ax, double y, ToPx&& to_px, const Metrics& m) {
  for (std::size_t i = 0; i < ax.ticks.size(); ++i) {
    const double x = std::round(to_px(ax.ticks[i]));
    c.fill_rect({x - 1, y, x + 1, y + m.tick}, frame_colour);
    c.text({x, y + m.tick + m.gap}, ax.labels[i], style(ink, m.s, Align::centre, Align::start));
  }
}

// Ticks and labels left of a vertical edge at x (right: to the right of it).
template <class ToPx>
void side_ticks(Canvas& c, const Axis& ax, double x, ToPx&& to_px, const Metrics& m, bool right = false) {
  for (std::size_t i = 0; i < ax.ticks.size(); ++i) {
    const double y = std::round(to_px(ax.ticks[i]));
    if (right) {
      c.fill_rect({x, y - 1, x + m.tick, y + 1}, frame_colour);
      c.text({x + m.tick + m.gap, y}, ax.labels[i], style(ink, m.s, Align::start, Align::centre));
    } else {
      c.fill_rect({x - m.tick, y - 1, x, y + 1}, frame_colour);
      c.text({x - m.tick - m.gap, y}, ax.labels[i], style(ink, m.s, Align::end, Align::centre));
    }
  }
}

// A rectangle's outline `w` px wide, just outside it.
void outline(Canvas& c, PixelRect r, Colour colour, double w) {
  c.fill_rect({r.x0 - w, r.y0 - w, r.x1 + w, r.y0}, colour);
  c.fill_rect({r.x0 - w, r.y1, r.x1 + w, r.y1 + w}, colour);
  c.fill_rect({r.x0 - w, r.y0, r.x0, r.y1}, colour);
  c.fill_rect({r.x1, r.y0, r.x1 + w, r.y1}, colour);
}

// The labels of a plot's two axes; the vertical one's left edge is at y_left.
struct AxisTitles {
  std::string_view x, y;
  double y_left = 0;
};

// The frame `frame_w` px wide just outside f.plot, ticks with their numbers below and
// left of it, and the axis titles.
void draw_axes(Canvas& c, const ChartFrame& f, double frame_w, const Axis& xa, const Axis& ya, const AxisTitles& titles,
               const Metrics& m) {
  const PixelRect& r = f.plot;
  outline(c, r, frame_colour, frame_w);
  bottom_ticks(
      c, xa, r.y1 + frame_w, [&](double v) { return f.to_pixel(v, 0).x; }, m);
  side_ticks(
      c, ya, r.x0 - frame_w, [&](double v) { return f.to_pixel(0, v).y; }, m);
  const double label_h = font_descent * m.s;
  if (!titles.x.empty())
    c.text({(r.x0 + r.x1) / 2, r.y1 + frame_w + m.tick + m.gap + label_h + 3 * m.gap}, titles.x,
           style(ink, m.s, Align::centre, Align::start));
  if (!titles.y.empty())
    c.text({titles.y_left, (r.y0 + r.y1) / 2}, titles.y, style(ink, m.s, Align::centre, Align::start, true));
}

bool fits_across(const std::vector<std::string>& labels, double spacing, double s) {
  return widest(labels, s) + 6 * s <= spacing;
}
bool fits_along(const std::vector<std::string>&, double spacing, double s) {
  return font_descent * s + 6 * s <= spacing;
}

// One legend row: a line sample, a marker or a filled swatch, and its label.
struct LegendEntry {
  enum class Mark : std::uint8_t { line, marker, swatch };
  Mark mark;
  Colour colour;
  double size;  // line width or marker diameter, px
  std::string label;
};

struct LegendBox {
  double width = 0, height = 0, row = 0, sample = 0;
};

LegendBox legend_box(const std::vector<LegendEntry>& entries, const Metrics& m) {
  LegendBox b;
  b.row = font_line * m.s + 2 * m.gap;
  b.sample = 16 * m.s;
  double label_w = 0;
  for (const LegendEntry& e : entries) label_w = std::max(label_w, text_size(e.label, m.s).x);
  b.width = m.pad + b.sample + m.pad + label_w + m.pad;
  b.height = m.pad + static_cast<double>(entries.size()) * b.row + m.pad - 2 * m.gap;
  return b;
}

void draw_legend(Canvas& c, const std::vector<LegendEntry>& entries, PixelPoint top_left, const Metrics& m) {
  const LegendBox b = legend_box(entries, m);
  const PixelRect r{top_left.x, top_left.y, top_left.x + b.width, top_left.y + b.height};
  c.fill_rect(r, colours::white, 0.92);
  outline(c, r, {170, 170, 170}, 1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const LegendEntry& e = entries[i];
    const double y = std::round(r.y0 + m.pad + (static_cast<double>(i) + 0.5) * b.row - m.gap);
    const double x0 = r.x0 + m.pad, x1 = x0 + b.sample, xm = (x0 + x1) / 2;
    switch (e.mark) {
      case LegendEntry::Mark::line: {
        const std::array<PixelPoint, 2> p{{{x0, y}, {x1, y}}};
        c.polyline(p, e.colour, std::min(e.size, b.row / 3));
        break;
      }
      case LegendEntry::Mark::marker:
        c.disc({xm, y}, std::min(e.size, b.row * 0.6) / 2, e.colour);
        break;
      case LegendEntry::Mark::swatch:
        c.fill_rect({x0, y - b.row / 3, x1, y + b.row / 3}, e.colour);
        outline(c, {x0, y - b.row / 3, x1, y + b.row / 3}, frame_colour, 1);
        break;
    }
    c.text({x1 + m.pad, y}, e.label, style(ink, m.s, Align::start, Align::centre));
  }
}

void check_image_size(int width, int height, const char* who) {
  if (width < min_chart_width || height < min_chart_height || width > max_image_side || height > max_image_side)
    invalid(std::string(who) + ": image size " + std::to_string(width) + " x " + std::to_string(height) +
            " is outside " + std::to_string(min_chart_width) + " x " + std::to_string(min_chart_height) + " .. " +
            std::to_string(max_image_side) + " x " + std::to_string(max_image_side));
}

}  // namespace

// ---- Colours ----

Colour plot_palette(std::size_t i) {
  static constexpr std::array<Colour, 6> p{colours::blue, colours::orange,   colours::green,
                                           colours::red,  colours::sky_blue, colours::purple};
  return p[i % p.size()];
}

Colour colour_ramp(double t) {
  // Hand-picked stops from dark purple to yellow whose lightness rises in about
  // equal steps (luma 24, 64, 99, 131, 178, 220), so equal value steps look equal.
  static constexpr std::array<Colour, 6> stops{
      {{65, 5, 85}, {70, 55, 130}, {45, 110, 142}, {35, 160, 130}, {120, 205, 80}, {250, 230, 40}}};
  if (!(t > 0)) return stops.front();
  if (t >= 1) return stops.back();
  const double x = t * (stops.size() - 1);
  const auto i = static_cast<std::size_t>(x);
  return lerp(stops[i], stops[i + 1], x - static_cast<double>(i));
}

// ---- Text ----

PixelPoint text_size(std::string_view text, double scale) {
  const TextBlock b = layout_text(text);
  if (b.text.empty()) return {0, 0};
  return {b.width * scale, block_height(b.lines) * scale};
}

// ---- Canvas ----

Canvas::Canvas(int width, int height, Colour background) : width_(width), height_(height) {
  if (width < 1 || height < 1 || width > max_image_side || height > max_image_side)
    invalid("Canvas: image size " + std::to_string(width) + " x " + std::to_string(height) + " is outside 1 x 1 .. " +
            std::to_string(max_image_side) + " x " + std::to_string(max_image_side));
  rgb_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  for (std::size_t i = 0; i < rgb_.size(); i += 3) {
    rgb_[i] = background.r;
    rgb_[i + 1] = background.g;
    rgb_[i + 2] = background.b;
  }
  unclip();
}

Colour Canvas::at(int x, int y) const {
  if (x < 0 || y < 0 || x >= width_ || y >= height_)
    throw std::out_of_range("Canvas::at(" + std::to_string(x) + ", " + std::to_string(y) + ") is outside the " +
                            std::to_string(width_) + " x " + std::to_string(height_) + " image");
  const std::size_t i = (static_cast<std::size_t>(y) * width_ + x) * 3;
  return {rgb_[i], rgb_[i + 1], rgb_[i + 2]};
}

void Canvas::clip(PixelRect r) {
  auto to_int = [](double v, int hi) { return std::isfinite(v) ? static_cast<int>(std::clamp(v, 0.0, 1.0 * hi)) : 0; };
  clip_ = {to_int(std::floor(r.x0), width_), to_int(std::floor(r.y0), height_), to_int(std::ceil(r.x1), width_),
           to_int(std::ceil(r.y1), height_)};
}

void Canvas::unclip() { clip_ = {0, 0, width_, height_}; }

void Canvas::blend(int x, int y, Colour c, double alpha) {
  if (x < clip_.x0 || y < clip_.y0 || x >= clip_.x1 || y >= clip_.y1 || !(alpha > 0)) return;
  alpha = std::min(alpha, 1.0);
  const std::size_t i = (static_cast<std::size_t>(y) * width_ + x) * 3;
  const Colour mixed = lerp({rgb_[i], rgb_[i + 1], rgb_[i + 2]}, c, alpha);
  rgb_[i] = mixed.r;
  rgb_[i + 1] = mixed.g;
  rgb_[i + 2] = mixed.b;
}

void Canvas::fill_rect(PixelRect r, Colour c, double opacity) {
  if (!(r.x0 < r.x1 && r.y0 < r.y1)) return;  // also NaN
  Mask mask(*this, r.x0, r.y0, r.x1, r.y1);
  mask.rect(r);
  mask.paint(*this, c, opacity);
}

void Canvas::polyline(std::span<const PixelPoint> points, Colour c, double width, bool closed) {
  if (!(width > 0 && width <= 1000)) invalid("Canvas::polyline: width " + std::to_string(width) + " px");
  if (points.empty()) return;
  double x0 = points[0].x, x1 = x0, y0 = points[0].y, y1 = y0;
  for (const PixelPoint& p : points) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) invalid("Canvas::polyline: a point is not finite");
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  const double hw = width / 2, reach = hw + 1;
  Mask mask(*this, x0 - reach, y0 - reach, x1 + reach, y1 + reach);
  if (mask.empty()) return;
  if (points.size() == 1) mask.disc(points[0], hw);
  for (std::size_t i = 0; i + 1 < points.size(); ++i) mask.segment(points[i], points[i + 1], hw);
  if (closed && points.size() > 2) mask.segment(points.back(), points.front(), hw);
  mask.paint(*this, c);
}

void Canvas::disc(PixelPoint centre, double radius, Colour c) {
  if (!(radius > 0) || !std::isfinite(centre.x) || !std::isfinite(centre.y) || !std::isfinite(radius)) return;
  Mask mask(*this, centre.x - radius - 1, centre.y - radius - 1, centre.x + radius + 1, centre.y + radius + 1);
  mask.disc(centre, radius);
  mask.paint(*this, c);
}

void Canvas::text(PixelPoint at, std::string_view text, const TextStyle& style) {
  if (!(style.scale > 0 && style.scale <= 100)) invalid("Canvas::text: scale " + std::to_string(style.scale));
  if (!std::isfinite(at.x) || !std::isfinite(at.y)) return;
  const TextBlock b = layout_text(text);
  if (b.text.empty()) return;
  const double s = style.scale;
  // Offsets of the block's top-left corner from `at`, in units along (u) and across
  // (v) the reading direction.
  const double u0 = style.h == Align::start ? 0 : style.h == Align::centre ? -b.width / 2 : -b.width;
  const double v_cap = (b.lines - 1) * font_line + font_cap;
  const double v0 = style.v == Align::start ? 0 : style.v == Align::centre ? -v_cap / 2 : -block_height(b.lines);
  // Whole-pixel origins keep integer-scaled glyphs crisp.
  const double ox = std::round(style.vertical ? at.x + v0 * s : at.x + u0 * s);
  const double oy = std::round(style.vertical ? at.y - u0 * s : at.y + v0 * s);
  const std::vector<PixelRect> quads = text_quads(b);
  auto place = [&](const PixelRect& q) -> PixelRect {
    if (style.vertical) return {ox + q.y0 * s, oy - q.x1 * s, ox + q.y1 * s, oy - q.x0 * s};
    return {ox + q.x0 * s, oy + q.y0 * s, ox + q.x1 * s, oy + q.y1 * s};
  };
  const PixelPoint size{b.width * s, block_height(b.lines) * s};
  const double span = size.x + size.y + 2;  // covers the block either way up
  if (style.background) {
    const double pad = 2 * s;
    const PixelRect box = place({0, 0, b.width, block_height(b.lines)});
    fill_rect({box.x0 - pad, box.y0 - pad, box.x1 + pad, box.y1 + pad}, *style.background, 0.85);
  }
  Mask glyphs(*this, ox - span, oy - span, ox + span, oy + span);
  for (const PixelRect& q : quads) glyphs.rect(place(q));
  glyphs.paint(*this, style.colour);
}

void Canvas::write_png(const std::filesystem::path& path) const {
  std::string png;
  auto sink = [](void* context, void* data, int size) {
    static_cast<std::string*>(context)->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
  };
  if (!stbi_write_png_to_func(sink, &png, width_, height_, 3, rgb_.data(), width_ * 3))
    throw FileError("cannot encode the PNG for '" + display_name(path) + "'");
  try {
    write_file_atomically(path, png);
  } catch (const FileError& e) {
    throw FileError("cannot write PNG '" + display_name(path) + "': " + e.what());
  }
}

// ---- Chart ----

Chart& Chart::line(std::vector<double> xs, std::vector<double> ys, Colour colour, std::string label, double width) {
  return add(Kind::line, std::move(xs), std::move(ys), colour, std::move(label), width);
}
Chart& Chart::step(std::vector<double> xs, std::vector<double> ys, Colour colour, std::string label, double width) {
  return add(Kind::step, std::move(xs), std::move(ys), colour, std::move(label), width);
}
Chart& Chart::points(std::vector<double> xs, std::vector<double> ys, Colour colour, std::string label, double size) {
  return add(Kind::points, std::move(xs), std::move(ys), colour, std::move(label), size);
}

Chart& Chart::add(Kind kind, std::vector<double> xs, std::vector<double> ys, Colour colour, std::string label,
                  double size) {
  const std::string name = "plot series " + (label.empty() ? "#" + std::to_string(series_.size()) : in_quotes(label));
  if (xs.empty()) invalid(name + " is empty");
  if (xs.size() != ys.size())
    invalid(name + " has " + std::to_string(xs.size()) + " x values but " + std::to_string(ys.size()) + " y values");
  for (std::size_t i = 0; i < xs.size(); ++i) {
    if (!std::isfinite(xs[i])) invalid(name + ": x[" + std::to_string(i) + "] is not finite");
    if (!std::isfinite(ys[i])) invalid(name + ": y[" + std::to_string(i) + "] is not finite");
  }
  if (!(size > 0 && size <= 100))
    invalid(name + ": " + (kind == Kind::points ? "marker size " : "line width ") + std::to_string(size) + " px");
  series_.push_back({kind, std::move(xs), std::move(ys), colour, std::move(label), size});
  return *this;
}

struct Chart::Layout {
  Metrics m;
  ChartFrame frame;
  Axis xa, ya;
  double label_h;
};

Chart::Layout Chart::layout(int width, int height) const {
  check_image_size(width, height, "Chart");
  check_limit(x_min, "Chart x_min");
  check_limit(x_max, "Chart x_max");
  check_limit(y_min, "Chart y_min");
  check_limit(y_max, "Chart y_max");
  if (series_.empty() && !(x_min && x_max && y_min && y_max))
    invalid("Chart" + (title.empty() ? std::string() : " " + in_quotes(title)) +
            ": nothing to plot (no series, and the axis ranges are not all set)");

  double dx0 = 0, dx1 = 1, dy0 = 0, dy1 = 1;
  if (!series_.empty()) {
    dx0 = dx1 = series_[0].xs[0];
    dy0 = dy1 = series_[0].ys[0];
    for (const Series& s : series_)
      for (std::size_t i = 0; i < s.xs.size(); ++i) {
        dx0 = std::min(dx0, s.xs[i]);
        dx1 = std::max(dx1, s.xs[i]);
        dy0 = std::min(dy0, s.ys[i]);
        dy1 = std::max(dy1, s.ys[i]);
      }
  }
  const auto [xlo, xhi] = axis_range(dx0, dx1, x_min, x_max, "Chart x");
  const auto [ylo, yhi] = axis_range(dy0, dy1, y_min, y_max, "Chart y");

  // Vertical layout first: it fixes the y ticks, whose labels' width sets the left
  // margin, which fixes the plot's width and so the x ticks.
  Layout l{metrics(width, height), {}, {}, {}, 0};
  const Metrics& m = l.m;
  l.label_h = font_descent * m.s;
  const double top = std::round(m.pad + (title.empty() ? m.pad : font_descent * m.title_s + 2 * m.pad));
  const double bottom = std::round(m.tick + m.gap + l.label_h + (x_label.empty() ? 0 : 3 * m.gap + l.label_h) + m.pad +
                                   m.gap);
  const double plot_h = height - top - bottom;
  const auto fits_y = [&](const std::vector<std::string>& t, double sp) { return fits_along(t, sp, m.s); };
  l.ya = make_axis(ylo, yhi, !y_min, !y_max, plot_h, 70 * m.s / 2, fits_y);
  const double left = std::round(m.pad + (y_label.empty() ? 0 : l.label_h + 3 * m.gap) + widest(l.ya.labels, m.s) +
                                 m.gap + m.tick);
  double right = 3 * m.pad;
  for (int pass = 0; pass < 2; ++pass) {
    const auto fits_x = [&](const std::vector<std::string>& t, double sp) { return fits_across(t, sp, m.s); };
    l.xa = make_axis(xlo, xhi, !x_min, !x_max, width - left - right, 100 * m.s / 2, fits_x);
    // The last x label is centred on the plot's right edge: leave room for its half.
    const std::string last = l.xa.labels.empty() ? std::string() : l.xa.labels.back();
    right = std::round(std::max(3 * m.pad, text_size(last, m.s).x / 2 + m.pad));
  }
  l.frame = {{left, top, width - right, top + plot_h}, l.xa.lo, l.xa.hi, l.ya.lo, l.ya.hi};
  if (width - right - left < 60 || plot_h < 60)
    invalid("Chart: a " + std::to_string(width) + " x " + std::to_string(height) +
            " image leaves no room for the plot inside its labels");
  return l;
}

PixelPoint ChartFrame::to_pixel(double x, double y) const {
  // Data far outside set limits map far off the image, but stay finite.
  return {std::clamp(plot.x0 + (x - x_lo) / (x_hi - x_lo) * (plot.x1 - plot.x0), -1e7, 1e7),
          std::clamp(plot.y1 - (y - y_lo) / (y_hi - y_lo) * (plot.y1 - plot.y0), -1e7, 1e7)};
}

ChartFrame Chart::frame(int width, int height) const { return layout(width, height).frame; }

Canvas Chart::draw(int width, int height) const {
  const Layout l = layout(width, height);
  const Metrics& m = l.m;
  const PixelRect& plot = l.frame.plot;
  const auto to_x = [&](double v) { return l.frame.to_pixel(v, 0).x; };
  const auto to_y = [&](double v) { return l.frame.to_pixel(0, v).y; };

  Canvas c(width, height);
  if (grid) {
    for (double t : l.xa.ticks) {
      const double x = std::round(to_x(t));
      if (x > plot.x0 + 1 && x < plot.x1 - 1) c.fill_rect({x, plot.y0, x + 1, plot.y1}, grid_colour);
    }
    for (double t : l.ya.ticks) {
      const double y = std::round(to_y(t));
      if (y > plot.y0 + 1 && y < plot.y1 - 1) c.fill_rect({plot.x0, y, plot.x1, y + 1}, grid_colour);
    }
  }
  draw_axes(c, l.frame, 2, l.xa, l.ya, {x_label, y_label, m.pad}, m);
  if (!title.empty())
    c.text({width / 2.0, 2 * m.pad}, title,
           style(colours::black, title_scale(title, width, m), Align::centre, Align::start));

  // Data: clipped to the plot, grown by the widest stroke so that a line along an
  // axis or a marker on it is drawn whole, over the frame.
  double grow = 0;
  for (const Series& s : series_) grow = std::max(grow, s.size / 2 + 1);
  c.clip({plot.x0 - grow, plot.y0 - grow, plot.x1 + grow, plot.y1 + grow});
  for (const Series& s : series_) {
    const std::vector<PixelPoint> px = pixels(s, l.frame);
    if (s.kind == Kind::points) {
      // A white rim keeps overlapping markers apart.
      for (const PixelPoint& p : px) {
        c.disc(p, s.size / 2 + 1, colours::white);
        c.disc(p, s.size / 2, s.colour);
      }
    } else {
      c.polyline(px, s.colour, s.size);
    }
  }
  c.unclip();
  place_legend(c, l);
  return c;
}

std::vector<PixelPoint> Chart::pixels(const Series& s, const ChartFrame& f) {
  std::vector<PixelPoint> px;
  px.reserve(s.kind == Kind::step ? 2 * s.xs.size() : s.xs.size());
  for (std::size_t i = 0; i < s.xs.size(); ++i) {
    if (s.kind == Kind::step && i > 0) px.push_back(f.to_pixel(s.xs[i], s.ys[i - 1]));
    px.push_back(f.to_pixel(s.xs[i], s.ys[i]));
  }
  return px;
}

namespace {
// How many of a series' markers (or, for a line, its pixels sampled every 3 px)
// fall inside r: what a legend placed there would hide.
std::size_t hidden_pixels(const std::vector<PixelPoint>& v, bool markers_only, const PixelRect& r) {
  const auto inside = [&](PixelPoint q) { return q.x >= r.x0 && q.x < r.x1 && q.y >= r.y0 && q.y < r.y1; };
  std::size_t hits = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    hits += inside(v[i]);
    if (markers_only || i + 1 == v.size()) continue;
    const PixelPoint a = v[i], b = v[i + 1];
    const int n = static_cast<int>(std::min(2000.0, std::hypot(b.x - a.x, b.y - a.y) / 3));
    for (int j = 1; j < n; ++j) hits += inside({a.x + (b.x - a.x) * j / n, a.y + (b.y - a.y) * j / n});
  }
  return hits;
}
}  // namespace

void Chart::place_legend(Canvas& c, const Layout& l) const {
  std::vector<LegendEntry> entries;
  for (const Series& s : series_)
    if (!s.label.empty())
      entries.push_back(
          {s.kind == Kind::points ? LegendEntry::Mark::marker : LegendEntry::Mark::line, s.colour, s.size, s.label});
  if (legend == LegendPlace::none || entries.empty()) return;
  const LegendBox box = legend_box(entries, l.m);
  const PixelRect& plot = l.frame.plot;
  const double inset = 2 * l.m.pad;
  // Top-left corners of the box: left, centred or right (0, 1, 2), top or bottom.
  const auto at = [&](int across, bool top) -> PixelPoint {
    const double x = across == 0   ? plot.x0 + inset
                     : across == 2 ? plot.x1 - inset - box.width
                                   : std::round((plot.x0 + plot.x1 - box.width) / 2);
    return {x, top ? plot.y0 + inset : plot.y1 - inset - box.height};
  };
  PixelPoint place;
  switch (legend) {
    case LegendPlace::top_left:
      place = at(0, true);
      break;
    case LegendPlace::top_right:
      place = at(2, true);
      break;
    case LegendPlace::bottom_left:
      place = at(0, false);
      break;
    case LegendPlace::bottom_right:
      place = at(2, false);
      break;
    default: {
      // Of the corners and the middles of the top and bottom edges, the place whose
      // box would hide the fewest markers and line pixels (lines sampled every 3 px);
      // on a tie, the first in this order.
      std::vector<std::vector<PixelPoint>> px;
      for (const Series& s : series_) px.push_back(pixels(s, l.frame));
      std::size_t fewest = SIZE_MAX;
      for (const PixelPoint o : {at(2, true), at(0, true), at(1, true), at(2, false), at(0, false), at(1, false)}) {
        const PixelRect r{o.x - 4, o.y - 4, o.x + box.width + 4, o.y + box.height + 4};
        std::size_t hits = 0;
        for (std::size_t k = 0; k < px.size(); ++k) hits += hidden_pixels(px[k], series_[k].kind == Kind::points, r);
        if (hits < fewest) {
          fewest = hits;
          place = o;
        }
      }
    }
  }
  draw_legend(c, entries, place, l.m);
}

void Chart::write_png(const std::filesystem::path& path, int width, int height) const {
  draw(width, height).write_png(path);
}

// ---- HeatMap ----

HeatMap::HeatMap(int columns, int rows, double cell_size, glm::vec2 origin)
    : columns_(columns), rows_(rows), cell_(cell_size), origin_(origin) {
  if (columns < 1 || rows < 1 || columns > 10000 || rows > 10000 || static_cast<long long>(columns) * rows > 16'000'000)
    invalid("HeatMap: " + std::to_string(columns) + " x " + std::to_string(rows) +
            " cells (each side 1..10000, at most 16 million cells)");
  // Sizes of plans, with room to spare: beyond them the axes would lose precision.
  if (!(cell_size >= 1e-6 && cell_size <= 1e6))
    invalid("HeatMap: cell size " + std::to_string(cell_size) + " m is outside 1e-6 .. 1e6 m");
  if (!(std::abs(origin.x) <= 1e9f && std::abs(origin.y) <= 1e9f)) invalid("HeatMap: the origin is not within +-1e9 m");
  values_.assign(static_cast<std::size_t>(columns) * static_cast<std::size_t>(rows), 0.0);
}

double& HeatMap::at(int column, int row) {
  if (column < 0 || row < 0 || column >= columns_ || row >= rows_)
    throw std::out_of_range("HeatMap::at(" + std::to_string(column) + ", " + std::to_string(row) + ") is outside the " +
                            std::to_string(columns_) + " x " + std::to_string(rows_) + " grid");
  return values_[static_cast<std::size_t>(row) * columns_ + column];
}
double HeatMap::at(int column, int row) const { return const_cast<HeatMap*>(this)->at(column, row); }

HeatMap& HeatMap::overlay(std::span<const glm::vec2> points, Colour colour, std::string label, double width,
                          bool closed) {
  const std::string name = "HeatMap overlay " +
                           (label.empty() ? "#" + std::to_string(overlays_.size()) : in_quotes(label));
  if (points.size() < 2) invalid(name + " has " + std::to_string(points.size()) + " points (at least 2)");
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y))
      invalid(name + ": point " + std::to_string(i) + " is not finite");
  if (!(width > 0 && width <= 100)) invalid(name + ": line width " + std::to_string(width) + " px");
  overlays_.push_back({{points.begin(), points.end()}, colour, std::move(label), width, closed});
  return *this;
}

HeatMap& HeatMap::label(glm::vec2 at, std::string text, Colour colour) {
  if (!std::isfinite(at.x) || !std::isfinite(at.y))
    invalid("HeatMap label " + in_quotes(text) + ": not at a finite point");
  labels_.push_back({at, std::move(text), colour});
  return *this;
}

struct HeatMap::Layout {
  Metrics m;
  HeatMapFrame frame;
  Axis xa, za, va;
  double vlo = 0, vhi = 1;
  std::vector<LegendEntry> entries;
  LegendBox box;
  double label_h = 0, z_label_w = 0, bar_label_w = 0;
};

HeatMap::Layout HeatMap::layout(int width, int height) const {
  check_image_size(width, height, "HeatMap");
  check_limit(value_min, "HeatMap value_min");
  check_limit(value_max, "HeatMap value_max");
  double vmin = std::numeric_limits<double>::infinity(), vmax = -vmin;
  bool no_data_cells = false;
  for (std::size_t i = 0; i < values_.size(); ++i) {
    const double v = values_[i];
    if (std::isinf(v))
      invalid("HeatMap: cell (" + std::to_string(i % columns_) + ", " + std::to_string(i / columns_) + ") is infinite");
    if (std::isnan(v)) {
      no_data_cells = true;
      continue;
    }
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
  }
  if (vmin > vmax && !(value_min && value_max)) invalid("HeatMap: no cell has a value and no value range is set");
  if (vmin > vmax) vmin = vmax = 0;
  Layout l{metrics(width, height), {}, {}, {}, {}, 0, 1, {}, {}, 0, 0, 0};
  std::tie(l.vlo, l.vhi) = axis_range(vmin, vmax, value_min, value_max, "HeatMap value");

  for (const Overlay& o : overlays_) {
    if (o.label.empty()) continue;
    // Several walls under one label make one entry.
    const bool seen = std::any_of(l.entries.begin(), l.entries.end(),
                                  [&](const LegendEntry& e) { return e.label == o.label && e.colour == o.colour; });
    if (!seen) l.entries.push_back({LegendEntry::Mark::line, o.colour, o.width, o.label});
  }
  if (no_data_cells) l.entries.push_back({LegendEntry::Mark::swatch, no_data, 0, "no data"});

  const Metrics& m = l.m;
  l.label_h = font_descent * m.s;
  const double bar_gap = 3 * m.pad, bar_w = 12 * m.s;
  if (!l.entries.empty()) l.box = legend_box(l.entries, m);
  const double top = std::round(m.pad + (title.empty() ? m.pad : font_descent * m.title_s + 2 * m.pad));
  const double bottom = std::round(m.tick + m.gap + l.label_h + (x_label.empty() ? 0 : 3 * m.gap + l.label_h) + m.pad);
  const double world_w = columns_ * cell_, world_h = rows_ * cell_;

  // Margins depend on the tick labels, which depend on the scale, which depends on
  // the margins: two passes settle it.
  l.bar_label_w = text_size("0.00", m.s).x;
  for (int pass = 0; pass < 2; ++pass) {
    const double left = std::round(m.pad + (z_label.empty() ? 0 : l.label_h + 3 * m.gap) + l.z_label_w + m.gap +
                                   m.tick);
    const double bar_side = bar_w + m.tick + m.gap + l.bar_label_w + (value_label.empty() ? 0 : 3 * m.gap + l.label_h);
    const double right = std::round(bar_gap + std::max(bar_side, l.box.width) + 2 * m.pad);
    const double avail_w = width - left - right, avail_h = height - top - bottom;
    if (avail_w < 60 || avail_h < 60)
      invalid("HeatMap: a " + std::to_string(width) + " x " + std::to_string(height) +
              " image leaves no room for the map inside its labels");
    const double ppm = std::min(avail_w / world_w, avail_h / world_h);  // pixels per metre, equal in x and z
    const double map_w = std::max(1.0, std::round(world_w * ppm)), map_h = std::max(1.0, std::round(world_h * ppm));
    // The map and its colour bar as one group, centred.
    const double x0 = std::round(left + (avail_w - map_w) / 2), y0 = std::round(top + (avail_h - map_h) / 2);
    HeatMapFrame& f = l.frame;
    f.map = {x0, y0, x0 + map_w, y0 + map_h};
    f.pixels_per_metre = map_w / world_w;
    f.origin = origin_;
    const double bar_h = l.entries.empty() ? map_h : std::max(60.0, map_h - l.box.height - 2 * m.pad);
    f.colour_bar = {f.map.x1 + bar_gap, f.map.y0, f.map.x1 + bar_gap + bar_w, f.map.y0 + bar_h};

    // The same tick step on x and z: the plan is drawn to scale, so are its ticks.
    const auto fits_x = [&](const std::vector<std::string>& t, double sp) { return fits_across(t, sp, m.s); };
    const auto fits_z = [&](const std::vector<std::string>& t, double sp) { return fits_along(t, sp, m.s); };
    const double ox = origin_.x, oz = origin_.y;
    l.xa = make_axis(ox, ox + world_w, false, false, map_w, 100 * m.s / 2, fits_x);
    l.za = make_axis(oz, oz + world_h, false, false, map_h, 100 * m.s / 2, fits_z, l.xa.step);
    if (l.za.step > l.xa.step)
      l.xa = make_axis(ox, ox + world_w, false, false, map_w, 100 * m.s / 2, fits_x, l.za.step);
    l.va = make_axis(l.vlo, l.vhi, false, false, bar_h, 70 * m.s / 2, fits_z);
    l.z_label_w = widest(l.za.labels, m.s);
    l.bar_label_w = widest(l.va.labels, m.s);
  }
  return l;
}

PixelPoint HeatMapFrame::to_pixel(glm::vec2 plan) const {
  return {map.x0 + (static_cast<double>(plan.x) - origin.x) * pixels_per_metre,
          map.y1 - (static_cast<double>(plan.y) - origin.y) * pixels_per_metre};
}

HeatMapFrame HeatMap::frame(int width, int height) const { return layout(width, height).frame; }

Canvas HeatMap::draw(int width, int height) const {
  const Layout l = layout(width, height);
  const Metrics& m = l.m;
  const PixelRect& map = l.frame.map;
  const PixelRect& bar = l.frame.colour_bar;
  const double ppm = l.frame.pixels_per_metre;
  const double range = l.vhi - l.vlo;

  Canvas c(width, height);
  // Each pixel takes the cell under its centre: crisp cell edges without seams.
  for (int py = static_cast<int>(map.y0); py < static_cast<int>(map.y1); ++py) {
    const int row = std::clamp(static_cast<int>((map.y1 - (py + 0.5)) / ppm / cell_), 0, rows_ - 1);
    for (int px = static_cast<int>(map.x0); px < static_cast<int>(map.x1); ++px) {
      const int col = std::clamp(static_cast<int>((px + 0.5 - map.x0) / ppm / cell_), 0, columns_ - 1);
      const double v = values_[static_cast<std::size_t>(row) * columns_ + col];
      c.blend(px, py, std::isnan(v) ? no_data : colour_ramp((v - l.vlo) / range), 1);
    }
  }
  // The plan's axes are those of a chart whose ranges are the map's extent.
  const ChartFrame axes{map, origin_.x, origin_.x + (map.x1 - map.x0) / ppm, origin_.y,
                        origin_.y + (map.y1 - map.y0) / ppm};
  const double z_left = map.x0 - 1 - m.tick - m.gap - l.z_label_w - 3 * m.gap - l.label_h;
  draw_axes(c, axes, 1, l.xa, l.za, {x_label, z_label, z_left}, m);
  if (!title.empty())
    // Just above the map, which is centred in the space left: the title stays with it.
    c.text({width / 2.0, map.y0 - 1.5 * m.pad}, title,
           style(colours::black, title_scale(title, width, m), Align::centre, Align::end));

  // The colour bar: one ramp colour a pixel row, low values at the bottom.
  const double bar_h = bar.y1 - bar.y0;
  for (int py = static_cast<int>(bar.y0); py < static_cast<int>(bar.y1); ++py)
    c.fill_rect({bar.x0, static_cast<double>(py), bar.x1, py + 1.0}, colour_ramp((bar.y1 - (py + 0.5)) / bar_h));
  outline(c, bar, frame_colour, 1);
  side_ticks(
      c, l.va, bar.x1 + 1, [&](double v) { return bar.y1 - (v - l.vlo) / range * bar_h; }, m, true);
  if (!value_label.empty())
    c.text({bar.x1 + 1 + m.tick + m.gap + l.bar_label_w + 3 * m.gap, (bar.y0 + bar.y1) / 2}, value_label,
           style(ink, m.s, Align::centre, Align::start, true));

  double grow = 0;
  for (const Overlay& o : overlays_) grow = std::max(grow, o.width / 2 + 1);
  c.clip({map.x0 - grow, map.y0 - grow, map.x1 + grow, map.y1 + grow});
  std::vector<PixelPoint> px;
  for (const Overlay& o : overlays_) {
    px.clear();
    for (const glm::vec2& p : o.points) px.push_back(l.frame.to_pixel(p));
    c.polyline(px, o.colour, o.width, o.closed);
  }
  c.unclip();
  for (const Label& lb : labels_) {
    TextStyle st = style(lb.colour, m.s, Align::centre, Align::centre);
    st.background = colours::white;
    c.text(l.frame.to_pixel(lb.at), lb.text, st);
  }
  if (!l.entries.empty()) draw_legend(c, l.entries, {bar.x0, map.y1 - l.box.height}, m);
  return c;
}

void HeatMap::write_png(const std::filesystem::path& path, int width, int height) const {
  draw(width, height).write_png(path);
}

}  // namespace simhuman::io
