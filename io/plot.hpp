// PNG charts for reports: line, step and scatter charts with titled axes, "nice"
// ticks and a legend (io::Chart), and heat maps of a floor plan with a colour bar
// and walls or exits drawn over them (io::HeatMap), on a small anti-aliased RGB
// raster (io::Canvas) that also draws text with stb_easy_font. Self-contained: no
// GUI, no fonts to install; PNG through stb_image_write (Debian libstb-dev).
//
// Text is ASCII (stb_easy_font's glyphs); a few common non-ASCII signs are written
// out ("²" -> "^2", "ρ" -> "rho", "°" -> "deg", "·" -> "*", "–" -> "-"), any other
// shows as '?'.
//
// Errors: bad data or sizes (NaN or infinite values, an empty or mismatched series,
// an image too small for its margins, an empty range) throw std::invalid_argument
// saying what and where; a PNG that cannot be written throws io::FileError naming
// the file.
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>

namespace simhuman::io {

/// An 8-bit sRGB colour.
struct Colour {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Colour&, const Colour&) = default;
};

/// Named colours. The data colours are those of plot_palette().
namespace colours {
inline constexpr Colour black{0, 0, 0};
inline constexpr Colour white{255, 255, 255};
inline constexpr Colour dark_grey{64, 64, 64};
inline constexpr Colour grey{128, 128, 128};
inline constexpr Colour light_grey{215, 215, 215};
inline constexpr Colour blue{0, 114, 178};
inline constexpr Colour orange{230, 159, 0};
inline constexpr Colour green{0, 158, 115};
inline constexpr Colour red{213, 50, 30};
inline constexpr Colour sky_blue{86, 180, 233};
inline constexpr Colour purple{204, 121, 167};
}  // namespace colours

/// The i-th of 6 series colours that stay distinct for colour-blind readers
/// (after Okabe and Ito's palette), repeating after the last.
Colour plot_palette(std::size_t i);

/// A perceptual colour ramp like viridis: t = 0 dark purple, through blue and green,
/// t = 1 yellow; lightness rises steadily, so it also reads in grey. t is clamped to
/// [0, 1]; NaN gives the t = 0 colour.
Colour colour_ramp(double t);

/// A point in pixels: x to the right, y down, (0, 0) the top-left corner of the image.
struct PixelPoint {
  double x = 0, y = 0;
};
/// A rectangle in pixels, [x0, x1) x [y0, y1).
struct PixelRect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

enum class Align : std::uint8_t { start, centre, end };

/// How text is drawn. scale 1 is stb_easy_font's size (capitals 7 px tall, 12 px a
/// line); 2 is the size for a 1000 x 700 chart. `h` aligns the reading direction,
/// `v` across it (centre: the middle of the capitals). Vertical text reads upwards.
struct TextStyle {
  Colour colour = colours::black;
  double scale = 2;
  Align h = Align::start;
  Align v = Align::start;
  bool vertical = false;
  /// A box of this colour behind the text (slightly see-through), so that it reads
  /// over a heat map.
  std::optional<Colour> background;
};

/// The size of text in pixels (width along its reading direction, height across it,
/// capitals and descenders included) before any rotation.
PixelPoint text_size(std::string_view text, double scale);

/// An RGB raster that draws with anti-aliased edges, clipped to a rectangle.
class Canvas {
 public:
  /// Throws std::invalid_argument unless 1 <= width, height <= 8192.
  Canvas(int width, int height, Colour background = colours::white);

  int width() const noexcept { return width_; }
  int height() const noexcept { return height_; }
  /// The pixel at (x, y); throws std::out_of_range outside the image.
  Colour at(int x, int y) const;
  /// Rows top to bottom, 3 bytes a pixel.
  const std::vector<std::uint8_t>& rgb() const noexcept { return rgb_; }

  /// Drawing is limited to `r` (and the image) until unclip().
  void clip(PixelRect r);
  void unclip();

  /// Fills a rectangle; fractional edges are blended. opacity in [0, 1].
  void fill_rect(PixelRect r, Colour c, double opacity = 1);
  /// Strokes a polyline `width` px wide with round joins and ends (closed: the last
  /// point joined to the first). Overlapping parts are not blended twice. Throws
  /// std::invalid_argument for a non-finite point or a width not in (0, 1000].
  void polyline(std::span<const PixelPoint> points, Colour c, double width, bool closed = false);
  /// A filled disc.
  void disc(PixelPoint centre, double radius, Colour c);
  /// Draws text anchored at `at` as the style aligns it. Newlines start new lines.
  /// Throws std::invalid_argument for a scale not in (0, 100].
  void text(PixelPoint at, std::string_view text, const TextStyle& style);

  /// Mixes `c` into pixel (x, y) by alpha in [0, 1], if it lies inside the clip.
  void blend(int x, int y, Colour c, double alpha);

  /// Writes the image as PNG (atomically). Throws FileError naming the file.
  void write_png(const std::filesystem::path& path) const;

  /// The clip as whole pixels: x in [x0, x1), y in [y0, y1).
  struct ClipBox {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  };
  ClipBox clip_box() const noexcept { return clip_; }

 private:
  int width_ = 0, height_ = 0;
  std::vector<std::uint8_t> rgb_;
  ClipBox clip_;
};

/// Where a chart's plot area lies in its image and what it shows.
struct ChartFrame {
  PixelRect plot;  ///< inside the axes
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  /// The pixel of a data point (kept within +-1e7 px, however far off it is).
  PixelPoint to_pixel(double x, double y) const;
};

enum class LegendPlace : std::uint8_t { best, top_left, top_right, bottom_left, bottom_right, none };

/// A 2-D chart of line, step and scatter series. Set the labels and ranges, add
/// series (drawn in the order added, so a reference curve added last lies over the
/// measured points), then draw() or write_png().
class Chart {
 public:
  std::string title;
  std::string x_label;  ///< with its units, e.g. "time (s)"
  std::string y_label;
  /// Axis limits; a limit left empty follows the data, rounded out to a tick (or,
  /// where the data reach that tick, 2.5% of the range beyond them).
  std::optional<double> x_min, x_max, y_min, y_max;
  /// Where the legend goes (best: of the corners and the middles of the top and
  /// bottom edges, the place that hides the fewest data); series
  /// without a label are not listed; no labelled series, no legend.
  LegendPlace legend = LegendPlace::best;
  bool grid = true;

  /// A polyline through (xs[i], ys[i]) in order, `width` px wide. Throws
  /// std::invalid_argument if the series is empty, xs and ys differ in length, a
  /// value is not finite, or the width is not in (0, 100] px.
  Chart& line(std::vector<double> xs, std::vector<double> ys, Colour colour, std::string label = {},
              double width = 2.5);
  /// A step line: ys[i] holds from xs[i] until xs[i + 1] (a count that changes at
  /// events, such as the people still inside). Same checks as line().
  Chart& step(std::vector<double> xs, std::vector<double> ys, Colour colour, std::string label = {},
              double width = 2.5);
  /// Filled round markers `size` px across. Same checks as line().
  Chart& points(std::vector<double> xs, std::vector<double> ys, Colour colour, std::string label = {}, double size = 7);

  /// Renders the chart. Throws std::invalid_argument if there is nothing to plot (no
  /// series and not all limits set), a limit is not finite, min >= max, a range is
  /// too narrow for its values (1e-12 of them) or reaches beyond +-1e300, or the
  /// image is smaller than 240 x 180 (or larger than 8192 a side).
  Canvas draw(int width = 1000, int height = 700) const;
  /// draw() and Canvas::write_png().
  void write_png(const std::filesystem::path& path, int width = 1000, int height = 700) const;
  /// The plot area and ranges draw() would use (to mark things on the image, or to
  /// test it). Same errors as draw().
  ChartFrame frame(int width = 1000, int height = 700) const;

 private:
  enum class Kind : std::uint8_t { line, step, points };
  struct Series {
    Kind kind;
    std::vector<double> xs, ys;
    Colour colour;
    std::string label;
    double size;  // line width or marker diameter, px
  };
  struct Layout;  // the frame with its ticks and sizes (plot.cpp)
  Chart& add(Kind kind, std::vector<double> xs, std::vector<double> ys, Colour colour, std::string label, double size);
  Layout layout(int width, int height) const;
  static std::vector<PixelPoint> pixels(const Series& s, const ChartFrame& f);
  void place_legend(Canvas& c, const Layout& l) const;

  std::vector<Series> series_;
};

/// Where a heat map's plan and colour bar lie in its image.
struct HeatMapFrame {
  PixelRect map;  ///< the grid's extent
  PixelRect colour_bar;
  double pixels_per_metre = 1;  ///< the same in x and z
  glm::vec2 origin{0.0f};       ///< the plan point at the map's bottom-left corner
  /// The pixel of a plan point (x, z).
  PixelPoint to_pixel(glm::vec2 plan) const;
};

/// A grid of values over a floor plan, seen from above with x to the right and z up
/// (plan coordinates: glm::vec2(x, z), metres), drawn with colour_ramp() and a
/// colour bar, at equal scale in x and z, with polylines (walls, exits) and labels
/// over it.
class HeatMap {
 public:
  /// columns x rows cells, each cell_size metres square; cell (c, r) covers
  /// x in [origin.x + c * cell_size, + cell_size), z likewise from origin.y with r.
  /// Values start at 0. Throws std::invalid_argument for a count outside 1..10000,
  /// more than 16 million cells, a cell size outside 1e-6 .. 1e6 m or an origin
  /// beyond +-1e9 m (or NaN).
  HeatMap(int columns, int rows, double cell_size, glm::vec2 origin = glm::vec2(0.0f));

  std::string title;
  std::string value_label = "value";  ///< the colour bar's label with units, e.g. "density (persons/m^2)"
  std::string x_label = "x (m)";
  std::string z_label = "z (m)";
  /// The values at the ends of the colour ramp; empty: the data's least and greatest.
  std::optional<double> value_min, value_max;
  /// Cells holding NaN have no data (outside the building, say) and show this colour.
  Colour no_data = {235, 235, 235};

  int columns() const noexcept { return columns_; }
  int rows() const noexcept { return rows_; }
  double cell_size() const noexcept { return cell_; }
  glm::vec2 origin() const noexcept { return origin_; }
  /// The value of cell (column, row); throws std::out_of_range outside the grid.
  double& at(int column, int row);
  double at(int column, int row) const;
  /// All values, row by row from row 0 (least z), columns() a row.
  std::span<double> values() noexcept { return values_; }
  std::span<const double> values() const noexcept { return values_; }

  /// A polyline over the map in plan coordinates (closed: a polygon's outline).
  /// Labelled ones are listed in a legend (one entry per label and colour). Throws
  /// std::invalid_argument for fewer than 2 points, a non-finite coordinate or a
  /// width not in (0, 100] px.
  HeatMap& overlay(std::span<const glm::vec2> points, Colour colour, std::string label = {}, double width = 3,
                   bool closed = false);
  /// Text centred at a plan point, on a white box.
  HeatMap& label(glm::vec2 at, std::string text, Colour colour = colours::black);

  /// Renders the map. Throws std::invalid_argument for an infinite value, no finite
  /// value and no limits, a value range as Chart::draw() rejects one, or an image
  /// smaller than 240 x 180 (or larger than 8192 a side).
  Canvas draw(int width = 1000, int height = 700) const;
  void write_png(const std::filesystem::path& path, int width = 1000, int height = 700) const;
  /// The map and colour bar draw() would use. Same errors as draw().
  HeatMapFrame frame(int width = 1000, int height = 700) const;

 private:
  struct Layout;  // the frame with its ticks, legend and sizes (plot.cpp)
  Layout layout(int width, int height) const;
  struct Overlay {
    std::vector<glm::vec2> points;
    Colour colour;
    std::string label;
    double width;
    bool closed;
  };
  struct Label {
    glm::vec2 at;
    std::string text;
    Colour colour;
  };

  int columns_, rows_;
  double cell_;
  glm::vec2 origin_;
  std::vector<double> values_;
  std::vector<Overlay> overlays_;
  std::vector<Label> labels_;
};

}  // namespace simhuman::io
