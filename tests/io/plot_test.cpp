// Tests for io/plot.hpp: charts and heat maps are written as PNG, read back with
// stb_image and checked where the data, axes, text and overlays must be (the
// frames the library reports say where); bad input gives an error that says what
// is wrong, never a crash. PlotSamples writes the report charts a person looks at
// to judge them: build/plot-samples/*.png.
#include "io/plot.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_STATIC
#include <stb/stb_image.h>
#pragma GCC diagnostic pop

#include "io/text_scanner.hpp"
#include "tests/io/io_test_util.hpp"

namespace simhuman::io {
namespace {

using test::TempDir;

constexpr double nan = std::numeric_limits<double>::quiet_NaN();

/// A PNG read back from disk, RGB.
struct Png {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  Colour at(double x, double y) const {
    const int xi = static_cast<int>(std::floor(x)), yi = static_cast<int>(std::floor(y));
    if (xi < 0 || yi < 0 || xi >= width || yi >= height) {
      ADD_FAILURE() << "pixel (" << x << ", " << y << ") is outside the " << width << " x " << height << " image";
      return {};
    }
    const std::size_t i = (static_cast<std::size_t>(yi) * width + xi) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
  Colour at(PixelPoint p) const { return at(p.x, p.y); }
};

Png read_png(const std::filesystem::path& path) {
  Png png;
  int channels = 0;
  stbi_uc* data = stbi_load(path.string().c_str(), &png.width, &png.height, &channels, 3);
  if (!data) {
    ADD_FAILURE() << "cannot read " << path << ": " << stbi_failure_reason();
    return png;
  }
  png.rgb.assign(data, data + static_cast<std::size_t>(png.width) * png.height * 3);
  stbi_image_free(data);
  return png;
}

double luma(Colour c) { return 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b; }
bool is_dark(Colour c) { return luma(c) < 110; }
bool is_red(Colour c) { return c.r > 170 && c.g < 90 && c.b < 90; }

std::string show(Colour c) {
  // snprintf, not "(" + ...: GCC 12 at -O3 warns falsely (-Wrestrict) on such chains.
  std::array<char, 32> buf{};
  std::snprintf(buf.data(), buf.size(), "(%d, %d, %d)", c.r, c.g, c.b);
  return buf.data();
}

/// Dark pixels in [x0, x1) x [y0, y1).
int dark_pixels(const Png& png, double x0, double y0, double x1, double y1) {
  int n = 0;
  for (int y = std::max(0, static_cast<int>(y0)); y < std::min(png.height, static_cast<int>(y1)); ++y)
    for (int x = std::max(0, static_cast<int>(x0)); x < std::min(png.width, static_cast<int>(x1)); ++x)
      n += is_dark(png.at(x, y));
  return n;
}

/// Runs f, which must throw E with a message holding `expect`.
template <class E, class F>
void expect_error(F&& f, const std::string& expect) {
  try {
    f();
    ADD_FAILURE() << "nothing was thrown; expected a message with \"" << expect << "\"";
  } catch (const E& e) {
    EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << "message: " << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "another exception than expected: " << e.what();
  }
}

/// A chart showing 0..size on both axes, so tests know where data go.
Chart square_chart(double size = 10) {
  Chart chart;
  chart.x_min = 0;
  chart.x_max = size;
  chart.y_min = 0;
  chart.y_max = size;
  return chart;
}

Chart diagonal_chart() {
  Chart chart = square_chart();
  chart.title = "Diagonal";
  chart.x_label = "time (s)";
  chart.y_label = "people";
  chart.line({0, 10}, {0, 10}, {220, 0, 0}, "rising", 3);
  return chart;
}

TEST(Plot, ChartPngHasTheSizeAsked) {
  TempDir dir;
  diagonal_chart().write_png(dir / "chart.png", 640, 480);
  const Png png = read_png(dir / "chart.png");
  EXPECT_EQ(png.width, 640);
  EXPECT_EQ(png.height, 480);
}

TEST(Plot, RedLineIsRedAlongItsPathOnly) {
  TempDir dir;
  const Chart chart = diagonal_chart();
  chart.write_png(dir / "chart.png");
  const Png png = read_png(dir / "chart.png");
  const ChartFrame f = chart.frame();
  for (double t = 0.5; t < 10; t += 0.5) {
    const Colour c = png.at(f.to_pixel(t, t));
    EXPECT_TRUE(is_red(c)) << "at data (" << t << ", " << t << "): " << show(c);
  }
  // Off the line: no red (white or a grid line).
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{2, 8}, {8, 2}, {5, 1}, {1, 6}})
    EXPECT_FALSE(is_red(png.at(f.to_pixel(x, y)))) << "at data (" << x << ", " << y << ")";
}

TEST(Plot, AxesTicksAndTextAreDarkInTheMargins) {
  TempDir dir;
  const Chart chart = diagonal_chart();
  chart.write_png(dir / "chart.png");
  const Png png = read_png(dir / "chart.png");
  const PixelRect p = chart.frame().plot;
  // The frame's left and bottom edges, just outside the plot.
  EXPECT_TRUE(is_dark(png.at(p.x0 - 1, (p.y0 + p.y1) / 2)));
  EXPECT_TRUE(is_dark(png.at((p.x0 + p.x1) / 2, p.y1 + 1)));
  // Tick labels and the y label left of the plot, tick labels and the x label below
  // it, the title above it: text is dark pixels there.
  EXPECT_GT(dark_pixels(png, 0, p.y0, p.x0 - 4, p.y1), 300);
  EXPECT_GT(dark_pixels(png, p.x0, p.y1 + 4, p.x1, png.height), 300);
  EXPECT_GT(dark_pixels(png, 0, 0, png.width, p.y0 - 4), 100);
  // The y label runs upwards in the leftmost strip: taller than wide there.
  const int strip = static_cast<int>(p.x0 / 3);
  int top = png.height, bottom = -1;
  for (int y = 0; y < png.height; ++y)
    for (int x = 0; x < strip; ++x)
      if (is_dark(png.at(x, y))) {
        top = std::min(top, y);
        bottom = std::max(bottom, y);
      }
  EXPECT_GT(bottom - top, 40) << "no vertical y label";
  // Without a title, nothing is above the plot (the top y label is beside it).
  Chart bare = diagonal_chart();
  bare.title.clear();
  bare.write_png(dir / "bare.png");
  const Png b = read_png(dir / "bare.png");
  const PixelRect bp = bare.frame().plot;
  EXPECT_EQ(dark_pixels(b, bp.x0, 0, b.width, bp.y0 - 4), 0);
}

TEST(Plot, AutomaticRangesRoundOutToNiceTicks) {
  Chart chart;
  chart.points({0.3, 4.2, 9.7}, {12, 47, 88}, colours::blue);
  const ChartFrame f = chart.frame();
  EXPECT_DOUBLE_EQ(f.x_lo, 0);
  EXPECT_DOUBLE_EQ(f.x_hi, 10);
  EXPECT_DOUBLE_EQ(f.y_lo, 10);
  EXPECT_DOUBLE_EQ(f.y_hi, 90);
  // One value: a range around it.
  Chart flat;
  flat.line({0, 1}, {5, 5}, colours::blue);
  EXPECT_LT(flat.frame().y_lo, 5);
  EXPECT_GT(flat.frame().y_hi, 5);
}

TEST(Plot, PointsStepsAndDrawingOrder) {
  TempDir dir;
  Chart chart = square_chart();
  chart.legend = LegendPlace::none;
  const Colour blue{0, 0, 230}, green{0, 170, 0};
  chart.points({5, 2}, {5, 2}, blue, "points", 14);
  chart.line({0, 10}, {5, 5}, {220, 0, 0}, "over the points", 4);  // added last, drawn last
  chart.step({0, 4, 8}, {8, 9, 9}, green, "step", 3);
  chart.write_png(dir / "chart.png");
  const Png png = read_png(dir / "chart.png");
  const ChartFrame f = chart.frame();
  EXPECT_TRUE(is_red(png.at(f.to_pixel(5, 5)))) << show(png.at(f.to_pixel(5, 5)));
  EXPECT_EQ(png.at(f.to_pixel(2, 2)), blue);
  // A step holds its value until the next x, then rises there.
  EXPECT_EQ(png.at(f.to_pixel(2, 8)), green);
  EXPECT_EQ(png.at(f.to_pixel(6, 9)), green);
  EXPECT_EQ(png.at(f.to_pixel(4, 8.5)), green);
  EXPECT_NE(png.at(f.to_pixel(2, 9)), green);
}

TEST(Plot, LegendListsLabelledSeriesWhereItHidesNoData) {
  TempDir dir;
  Chart chart = square_chart();
  // Data along the top: the legend must go to a bottom corner and hide none of it.
  chart.line({0, 10}, {9, 9}, {220, 0, 0}, "a long label for the legend", 3);
  chart.write_png(dir / "chart.png");
  const Png png = read_png(dir / "chart.png");
  const ChartFrame f = chart.frame();
  for (double x = 0.25; x < 10; x += 0.25) EXPECT_TRUE(is_red(png.at(f.to_pixel(x, 9)))) << "at x " << x;
  const double mid = (f.plot.y0 + f.plot.y1) / 2;
  EXPECT_GT(dark_pixels(png, f.plot.x0 + 4, mid, f.plot.x1 - 4, f.plot.y1 - 4), 200) << "no legend text";
  // Placed by hand, top left: its text is there, over the empty plot.
  chart.legend = LegendPlace::top_left;
  chart.write_png(dir / "left.png");
  const Png left = read_png(dir / "left.png");
  EXPECT_GT(dark_pixels(left, f.plot.x0 + 4, f.plot.y0 + 4, (f.plot.x0 + f.plot.x1) / 2, mid), 200);
  EXPECT_EQ(dark_pixels(left, f.plot.x0 + 4, mid, f.plot.x1 - 4, f.plot.y1 - 4), 0);
}

TEST(Plot, LargerImagesGetLargerText) {
  Chart chart = diagonal_chart();
  const ChartFrame small = chart.frame(500, 350), large = chart.frame(1600, 1100);
  // Margins scale with the text.
  EXPECT_GT(large.plot.x0, 1.5 * small.plot.x0);
  EXPECT_GT(large.plot.y0, 1.5 * small.plot.y0);
  EXPECT_NO_THROW(chart.draw(500, 350));
  EXPECT_NO_THROW(chart.draw(1600, 1100));
}

TEST(Plot, BadChartInputGivesClearErrors) {
  using std::invalid_argument;
  Chart chart;
  expect_error<invalid_argument>(
      [&] {
        chart.line({0, nan}, {1, 2}, colours::red, "speed");
      },
      "'speed': x[1] is not finite");
  expect_error<invalid_argument>([&] { chart.points({0, 1}, {1, INFINITY}, colours::red); }, "y[1] is not finite");
  expect_error<invalid_argument>([&] { chart.line({}, {}, colours::red, "empty"); }, "'empty' is empty");
  expect_error<invalid_argument>([&] { chart.step({1, 2, 3}, {1, 2}, colours::red); }, "3 x values but 2 y values");
  expect_error<invalid_argument>([&] { chart.line({1, 2}, {1, 2}, colours::red, "w", 0); }, "line width");
  expect_error<invalid_argument>([&] { (void)chart.draw(); }, "nothing to plot");
  chart.line({0, 1}, {0, 1}, colours::red);
  expect_error<invalid_argument>([&] { (void)chart.draw(0, 700); }, "image size 0 x 700");
  expect_error<invalid_argument>([&] { (void)chart.draw(1000, -5); }, "image size");
  expect_error<invalid_argument>([&] { (void)chart.draw(100000, 700); }, "image size");
  chart.x_min = 2;
  chart.x_max = 2;
  expect_error<invalid_argument>([&] { (void)chart.draw(); }, "minimum must be less than the maximum");
  chart.x_max = 2 + 1e-14;
  expect_error<invalid_argument>([&] { (void)chart.draw(); }, "too narrow");
  chart.x_max = nan;
  expect_error<invalid_argument>([&] { (void)chart.draw(); }, "x_max is not finite");
  chart.x_min.reset();
  chart.x_max.reset();
  chart.line({0, 1}, {-1e308, 1e308}, colours::red);
  expect_error<invalid_argument>([&] { (void)chart.draw(); }, "beyond +-1e300");
  expect_error<invalid_argument>([] { Canvas c(0, 10); }, "image size 0 x 10");
}

TEST(Plot, UnwritablePathNamesTheFile) {
  TempDir dir;
  const Chart chart = diagonal_chart();
  const auto missing = dir / "no such folder" / "chart.png";
  expect_error<FileError>([&] { chart.write_png(missing); }, display_name(missing));
  std::filesystem::create_directories(dir / "a folder");
  expect_error<FileError>([&] { chart.write_png(dir / "a folder"); }, display_name(dir / "a folder"));
  EXPECT_FALSE(std::filesystem::exists(missing));
}

TEST(Plot, DataFarOutsideSetRangesIsClippedNotACrash) {
  TempDir dir;
  Chart chart = square_chart(1);
  chart.line({-1e300, 0.5, 1e300}, {-1e300, 0.5, 1e308}, colours::red);
  chart.points({1e300, -1e300}, {0.5, 0.5}, colours::blue);
  EXPECT_NO_THROW(chart.write_png(dir / "far.png"));
  EXPECT_EQ(read_png(dir / "far.png").width, 1000);
}

TEST(Plot, TextTakesAnyBytes) {
  Canvas c(300, 100);
  // Control bytes, broken UTF-8 and signs the font lacks come out as '?', a few
  // as their ASCII spelling.
  EXPECT_NO_THROW(c.text({10, 10}, "a\x01\x7f\xff\xc3 \xe2\x82 \xf0\x9f\x98\x80 z\n\tsecond", TextStyle{}));
  EXPECT_DOUBLE_EQ(text_size("\xcf\x81", 2).x, text_size("rho", 2).x);
  EXPECT_DOUBLE_EQ(text_size("m\xc2\xb2", 1).x, text_size("m^2", 1).x);
  EXPECT_DOUBLE_EQ(text_size("", 2).x, 0);
  EXPECT_GT(text_size("two\nlines", 1).y, text_size("one", 1).y);
  // Text at a far-off point draws nothing.
  EXPECT_NO_THROW(c.text({1e300, -1e300}, "far", TextStyle{}));
  TextStyle vertical;
  vertical.vertical = true;
  vertical.h = Align::centre;
  EXPECT_NO_THROW(c.text({50, 50}, "up", vertical));
}

TEST(Plot, CanvasDrawsAndRejectsNonFinitePoints) {
  Canvas c(100, 100);
  const std::vector<PixelPoint> line{{10, 50}, {90, 50}};
  c.polyline(line, {0, 0, 255}, 4);
  EXPECT_EQ(c.at(50, 50), (Colour{0, 0, 255}));
  EXPECT_EQ(c.at(50, 40), colours::white);
  const std::vector<PixelPoint> bad{{10, 50}, {nan, 50}};
  expect_error<std::invalid_argument>([&] { c.polyline(bad, colours::red, 2); }, "not finite");
  expect_error<std::invalid_argument>([&] { c.polyline(line, colours::red, 0); }, "width");
  EXPECT_THROW((void)c.at(100, 0), std::out_of_range);
  // Clipped: nothing outside the box.
  c.clip({0, 0, 50, 100});
  const std::vector<PixelPoint> low{{10, 80}, {90, 80}};
  c.polyline(low, colours::red, 4);
  EXPECT_EQ(c.at(30, 80), colours::red);
  EXPECT_EQ(c.at(70, 80), colours::white);
}

TEST(Plot, ColourRampGetsLighterAndYellower) {
  double last = -1;
  for (int i = 0; i <= 20; ++i) {
    const double l = luma(colour_ramp(i / 20.0));
    EXPECT_GT(l, last) << "at t " << i / 20.0;
    last = l;
  }
  EXPECT_EQ(colour_ramp(nan), colour_ramp(0));
  EXPECT_EQ(colour_ramp(-3), colour_ramp(0));
  EXPECT_EQ(colour_ramp(7), colour_ramp(1));
  EXPECT_NE(plot_palette(0), plot_palette(1));
  EXPECT_EQ(plot_palette(6), plot_palette(0));
  const Colour hot = colour_ramp(1);
  EXPECT_GT(hot.r, 200);
  EXPECT_GT(hot.g, 200);
  EXPECT_LT(hot.b, 100);
}

HeatMap small_map() {
  HeatMap map(4, 2, 1.0, {10.0f, -1.0f});  // x 10..14 m, z -1..1 m
  map.title = "Density";
  map.value_label = "density (persons/m^2)";
  map.at(3, 1) = 4;  // hot: top right
  map.at(0, 0) = 0;  // cold: bottom left
  map.at(1, 0) = 1;
  map.at(2, 1) = nan;  // no data
  return map;
}

TEST(Plot, HeatMapHotCellIsBrighterAndYellowerWhereItBelongs) {
  TempDir dir;
  const HeatMap map = small_map();
  map.write_png(dir / "map.png");
  const Png png = read_png(dir / "map.png");
  EXPECT_EQ(png.width, 1000);
  EXPECT_EQ(png.height, 700);
  const HeatMapFrame f = map.frame();
  const PixelPoint hot_px = f.to_pixel({13.5f, 0.5f}), cold_px = f.to_pixel({10.5f, -0.5f});
  // x to the right, z up: the hot cell (column 3, row 1) is top right.
  EXPECT_GT(hot_px.x, cold_px.x);
  EXPECT_LT(hot_px.y, cold_px.y);
  const Colour hot = png.at(hot_px), cold = png.at(cold_px);
  EXPECT_GT(luma(hot), luma(cold) + 100) << show(hot) << " vs " << show(cold);
  EXPECT_GT(hot.r + hot.g, 2 * hot.b + 200) << "not yellow: " << show(hot);
  EXPECT_EQ(hot, colour_ramp(1));
  EXPECT_EQ(cold, colour_ramp(0));
  EXPECT_EQ(png.at(f.to_pixel({12.5f, 0.5f})), map.no_data);
  // Equal scale in x and z: 4 m by 2 m is twice as wide as high.
  EXPECT_NEAR((f.map.x1 - f.map.x0) / (f.map.y1 - f.map.y0), 2.0, 0.01);
  // The colour bar: dark purple at the bottom, yellow at the top, right of the map.
  EXPECT_GT(f.colour_bar.x0, f.map.x1);
  const double bx = (f.colour_bar.x0 + f.colour_bar.x1) / 2;
  EXPECT_GT(luma(png.at(bx, f.colour_bar.y0 + 2)), luma(png.at(bx, f.colour_bar.y1 - 2)) + 100);
  // Its tick labels and label are text to the right of it.
  EXPECT_GT(dark_pixels(png, f.colour_bar.x1 + 4, f.colour_bar.y0, png.width, f.colour_bar.y1), 300);
}

TEST(Plot, HeatMapOverlaysAndLabelsAreDrawnInTheirColours) {
  TempDir dir;
  HeatMap map = small_map();
  const Colour magenta{255, 0, 255}, exit_green{0, 200, 0};
  const std::vector<glm::vec2> wall{{10.5f, 0.0f}, {13.5f, 0.0f}};
  const std::vector<glm::vec2> exit{{14.0f, -1.0f}, {14.0f, 1.0f}};
  const std::vector<glm::vec2> square{{10.2f, -0.8f}, {10.8f, -0.8f}, {10.8f, -0.2f}, {10.2f, -0.2f}};
  map.overlay(wall, magenta, "walls", 4)
      .overlay(exit, exit_green, "exit", 6)
      .overlay(square, magenta, "walls", 3, true);
  map.label({12.0f, 0.5f}, "hall", colours::black);
  map.write_png(dir / "map.png");
  const Png png = read_png(dir / "map.png");
  const HeatMapFrame f = map.frame();
  for (float x = 10.6f; x < 13.5f; x += 0.2f) EXPECT_EQ(png.at(f.to_pixel({x, 0.0f})), magenta) << "at x " << x;
  EXPECT_EQ(png.at(f.to_pixel({14.0f, 0.3f})), exit_green);
  // The closed polygon's last edge, back to the first point.
  EXPECT_EQ(png.at(f.to_pixel({10.2f, -0.5f})), magenta);
  EXPECT_NE(png.at(f.to_pixel({10.5f, -0.5f})), magenta);  // inside: the cell's colour
  // The label: dark text on a light box.
  const PixelPoint at = f.to_pixel({12.0f, 0.5f});
  EXPECT_GT(dark_pixels(png, at.x - 30, at.y - 10, at.x + 30, at.y + 10), 30);
  // A legend with one "walls" entry, one "exit" and "no data", under the colour bar.
  EXPECT_GT(dark_pixels(png, f.colour_bar.x0, f.colour_bar.y1 + 4, png.width, f.map.y1), 200);
}

TEST(Plot, BadHeatMapInputGivesClearErrors) {
  using std::invalid_argument;
  expect_error<invalid_argument>([] { HeatMap m(0, 5, 1.0); }, "0 x 5 cells");
  expect_error<invalid_argument>([] { HeatMap m(5, 5, -1.0); }, "cell size");
  expect_error<invalid_argument>([] { HeatMap m(5, 5, nan); }, "cell size");
  expect_error<invalid_argument>([] { HeatMap m(5, 5, 1e300); }, "cell size");
  expect_error<invalid_argument>([] { HeatMap m(5, 5, 1.0, {std::nanf(""), 0.0f}); }, "origin");
  expect_error<invalid_argument>([] { HeatMap m(100000, 100000, 1.0); }, "cells");
  HeatMap map(3, 2, 0.5);
  EXPECT_THROW(map.at(3, 0), std::out_of_range);
  EXPECT_THROW(map.at(0, -1), std::out_of_range);
  const std::vector<glm::vec2> one{{1.0f, 1.0f}};
  expect_error<invalid_argument>([&] { map.overlay(one, colours::black, "walls"); }, "'walls' has 1 points");
  const std::vector<glm::vec2> bad{{1.0f, 1.0f}, {std::nanf(""), 0.0f}};
  expect_error<invalid_argument>([&] { map.overlay(bad, colours::black); }, "point 1 is not finite");
  map.at(2, 1) = INFINITY;
  expect_error<invalid_argument>([&] { (void)map.draw(); }, "cell (2, 1) is infinite");
  map.at(2, 1) = 0;
  expect_error<invalid_argument>([&] { (void)map.draw(10, 10); }, "image size 10 x 10");
  map.value_min = 3;
  map.value_max = 1;
  expect_error<invalid_argument>([&] { (void)map.draw(); }, "minimum must be less than the maximum");
  HeatMap empty(2, 2, 1.0);
  for (double& v : empty.values()) v = nan;
  expect_error<invalid_argument>([&] { (void)empty.draw(); }, "no cell has a value");
  empty.value_min = 0;
  empty.value_max = 1;
  EXPECT_NO_THROW((void)empty.draw());
  TempDir dir;
  expect_error<FileError>([&] { small_map().write_png(dir / "none" / "map.png"); }, "none/map.png");
}

// ---- The charts of a crowd report, written for a person to look at ----

/// A report's chart: a title, labelled axes, both starting at 0.
Chart report_chart(std::string title, std::string x_label, std::string y_label) {
  Chart chart;
  chart.title = std::move(title);
  chart.x_label = std::move(x_label);
  chart.y_label = std::move(y_label);
  chart.x_min = 0;
  chart.y_min = 0;
  return chart;
}

std::filesystem::path sample_dir() {
  const auto dir = std::filesystem::path(SIMHUMAN_BINARY_DIR) / "plot-samples";
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(PlotSamples, FundamentalDiagram) {
  // Speed against density, measured points around Weidmann's curve drawn over them.
  const auto weidmann = [](double rho) { return 1.34 * (1 - std::exp(-1.913 * (1 / rho - 1 / 5.4))); };
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> density(0.5, 4.0);
  std::normal_distribution<double> scatter(0, 0.08);
  std::vector<double> rho, v, curve_rho, curve_v;
  for (int i = 0; i < 300; ++i) {
    rho.push_back(density(rng));
    v.push_back(std::max(0.0, weidmann(rho.back()) + scatter(rng)));
  }
  for (int i = 0; i <= 200; ++i) {
    curve_rho.push_back(0.5 + 3.5 * i / 200);
    curve_v.push_back(weidmann(curve_rho.back()));
  }
  Chart chart = report_chart("Fundamental diagram", "density (persons/m\xc2\xb2)", "speed (m/s)");
  chart.points(rho, v, colours::blue, "simulated", 7);
  chart.line(curve_rho, curve_v, colours::red, "Weidmann (1993)", 3);
  const auto path = sample_dir() / "fundamental_diagram.png";
  chart.write_png(path);
  const Png png = read_png(path);
  EXPECT_EQ(png.width, 1000);
  const PixelPoint on_curve = chart.frame().to_pixel(2.0, weidmann(2.0));
  EXPECT_TRUE(is_red(png.at(on_curve))) << show(png.at(on_curve));
}

TEST(PlotSamples, PeopleInside) {
  // An evacuation: 500 people, the first out after 8 s, the last stragglers slower.
  std::mt19937 rng(11);
  std::exponential_distribution<double> gap(4.0);
  std::vector<double> t{0}, inside{500};
  double now = 8;
  for (int left = 499; left >= 0; --left) {
    now += gap(rng) * (left < 50 ? 3 : 1);
    t.push_back(now);
    inside.push_back(left);
  }
  Chart chart = report_chart("People still inside", "time (s)", "people inside");
  chart.step(t, inside, colours::blue, "simulation", 2.5);
  const auto path = sample_dir() / "people_inside.png";
  chart.write_png(path);
  const Png png = read_png(path);
  EXPECT_EQ(png.at(chart.frame().to_pixel(4, 500)), colours::blue);
}

TEST(PlotSamples, DensityHeatMap) {
  // A 30 m x 20 m floor in two halls joined by a doorway, one exit on the right;
  // a crowd gathers at the exit.
  HeatMap map(60, 40, 0.5);
  map.title = "Density, 30 m x 20 m floor";
  map.value_label = "density (persons/m\xc2\xb2)";
  map.value_min = 0;
  for (int r = 0; r < map.rows(); ++r)
    for (int c = 0; c < map.columns(); ++c) {
      const double x = (c + 0.5) * 0.5, z = (r + 0.5) * 0.5;
      map.at(c, r) = 4.0 * std::exp(-((x - 27) * (x - 27) + (z - 10) * (z - 10)) / 18) +
                     0.6 * std::exp(-((x - 9) * (x - 9) + (z - 12) * (z - 12)) / 30);
    }
  // Outside the building: a notch at the bottom left with no data.
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 12; ++c) map.at(c, r) = nan;
  const std::vector<std::vector<glm::vec2>> walls{
      {{30, 8}, {30, 0}, {6, 0}, {6, 4}, {0, 4}, {0, 20}, {30, 20}, {30, 12}},
      {{15, 0}, {15, 8.5f}},
      {{15, 11.5f}, {15, 20}}};
  for (const auto& w : walls) map.overlay(w, colours::black, "walls", 4);
  const std::vector<glm::vec2> exit{{30, 8}, {30, 12}};
  map.overlay(exit, colours::red, "exit", 6);
  map.label({7.5f, 17}, "hall A").label({22.5f, 17}, "hall B");
  const auto path = sample_dir() / "density_heat_map.png";
  map.write_png(path);
  const Png png = read_png(path);
  const HeatMapFrame f = map.frame();
  EXPECT_GT(luma(png.at(f.to_pixel({27, 10}))), luma(png.at(f.to_pixel({20, 5}))) + 100);
  EXPECT_EQ(png.at(f.to_pixel({30, 10})), colours::red);
}

}  // namespace
}  // namespace simhuman::io
