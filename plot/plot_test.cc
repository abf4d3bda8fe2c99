#include "plot/plot.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/testing/testing.h"

namespace labial::plot {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::VectorXd Linspace(int n, double a, double b) { return Eigen::VectorXd::LinSpaced(n, a, b); }

// The RGB colour at a pixel of a rendered figure.
Color At(const std::vector<std::uint8_t>& rgb, int width, double col, double row) {
  const std::size_t i = 3 * (static_cast<std::size_t>(std::lround(row)) * width +
                             static_cast<std::size_t>(std::lround(col)));
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

bool Near(const Color& a, const Color& b, int tolerance = 40) {
  return std::abs(a.r - b.r) <= tolerance && std::abs(a.g - b.g) <= tolerance &&
         std::abs(a.b - b.b) <= tolerance;
}

// Whether some pixel within `radius` of (col, row) has colour `c`.
bool Around(const std::vector<std::uint8_t>& rgb, int width, int height, double col, double row,
            const Color& c, int radius = 2) {
  for (int dr = -radius; dr <= radius; ++dr) {
    for (int dc = -radius; dc <= radius; ++dc) {
      const double r = row + dr, q = col + dc;
      if (r < 0 || q < 0 || r >= height || q >= width) continue;
      if (Near(At(rgb, width, q, r), c)) return true;
    }
  }
  return false;
}

Figure TwoPanels() {
  Figure figure;
  figure.title = "vcv_apa";
  Panel& la = figure.panels.emplace_back();
  la.y_label = "LA";
  la.y_unit = "mm";
  la.y_min = 0.0;
  la.y_max = 10.0;
  Series constant;
  constant.label = "measured";
  constant.x = Linspace(101, 0.0, 1.0);
  constant.y = Eigen::VectorXd::Constant(101, 5.0);
  constant.color = Color{255, 0, 0};
  for (int i = 40; i <= 60; ++i) constant.y[i] = kNaN;  // a gap from 0.40 to 0.60 s
  la.series.push_back(constant);
  Series dashed;
  dashed.label = "predicted";
  dashed.x = Linspace(101, 0.0, 1.0);
  dashed.y = Eigen::VectorXd::Constant(101, 8.0);
  dashed.color = Color{0, 0, 255};
  dashed.dashed = true;
  la.series.push_back(dashed);
  Panel& pr = figure.panels.emplace_back();
  pr.y_label = "PR";
  pr.y_unit = "mm";
  Series ramp;
  ramp.x = Linspace(11, 0.0, 1.0);
  ramp.y = Linspace(11, -2.0, 2.0);
  ramp.color = Color{0, 160, 0};
  pr.series.push_back(ramp);
  figure.phones = {{0.0, 0.3, "a"}, {0.3, 0.45, "p"}, {0.45, 1.0, "a"}};
  return figure;
}

TEST(Plot, WritesAPngOfTheRequestedSize) {
  testing::TempDir dir;
  WritePng(dir / "fig.png", TwoPanels(), 900, 600);
  const cv::Mat image = cv::imread((dir / "fig.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty());
  EXPECT_EQ(image.cols, 900);
  EXPECT_EQ(image.rows, 600);
}

TEST(Plot, SeriesPixelsAppearWhereExpectedAndGapsStayEmpty) {
  std::vector<PanelLayout> layouts;
  const int w = 1000, h = 700;
  const std::vector<std::uint8_t> rgb = Render(TwoPanels(), w, h, &layouts);
  ASSERT_EQ(rgb.size(), static_cast<std::size_t>(w * h * 3));
  ASSERT_EQ(layouts.size(), 2u);
  const PanelLayout& la = layouts[0];
  EXPECT_EQ(la.y_min, 0.0);
  EXPECT_EQ(la.y_max, 10.0);
  EXPECT_EQ(la.x_min, 0.0);
  EXPECT_EQ(la.x_max, 1.0);
  const Color red{255, 0, 0}, blue{0, 0, 255}, green{0, 160, 0};
  // The constant series at y = 5: red on both sides of the gap, not inside it.
  for (double x : {0.1, 0.2, 0.3, 0.7, 0.8}) {
    const auto p = la.ToPixel(x, 5.0);
    EXPECT_TRUE(Around(rgb, w, h, p[0], p[1], red)) << "x = " << x;
  }
  for (double x : {0.45, 0.5, 0.55}) {
    const auto p = la.ToPixel(x, 5.0);
    EXPECT_FALSE(Around(rgb, w, h, p[0], p[1], red, 1)) << "gap joined at x = " << x;
  }
  // Nothing red far from the line.
  const auto off = la.ToPixel(0.2, 2.0);
  EXPECT_FALSE(Around(rgb, w, h, off[0], off[1], red, 3));
  // The dashed series: blue along y = 8 with gaps between dashes.
  int on = 0, off_count = 0;
  const auto a = la.ToPixel(0.05, 8.0), b = la.ToPixel(0.6, 8.0);
  for (int col = static_cast<int>(a[0]); col < static_cast<int>(b[0]); ++col) {
    (Near(At(rgb, w, col, a[1]), blue) ? on : off_count)++;
  }
  EXPECT_GT(on, 0);
  EXPECT_GT(off_count, on / 4) << "a dashed line must have gaps";
  // The ramp in the second panel goes from -2 to 2.
  const PanelLayout& pr = layouts[1];
  EXPECT_LE(pr.y_min, -2.0);
  EXPECT_GE(pr.y_max, 2.0);
  EXPECT_GT(pr.top, la.bottom);
  for (double x : {0.15, 0.5, 0.85}) {
    const auto p = pr.ToPixel(x, -2.0 + 4.0 * x);
    EXPECT_TRUE(Around(rgb, w, h, p[0], p[1], green)) << "x = " << x;
  }
  // A phone boundary (0.3 s) is drawn through the panel where no series passes.
  const auto boundary = la.ToPixel(0.3, 1.0);
  EXPECT_TRUE(Around(rgb, w, h, boundary[0], boundary[1], Color{120, 120, 170}, 3));
}

TEST(Plot, RejectsEmptyFiguresAndMismatchedSeries) {
  EXPECT_THROW(Render(Figure(), 800, 600), UsageError);
  Figure figure = TwoPanels();
  figure.panels[0].series[0].y.resize(3);
  EXPECT_THROW(Render(figure, 800, 600), UsageError);
  EXPECT_THROW(Render(TwoPanels(), 100, 100), UsageError);
}

TEST(Plot, ScatterAndBarsDrawTheirPoints) {
  Figure figure;
  figure.x_label = "vowel";
  figure.x_unit = "";
  Panel& bars = figure.panels.emplace_back();
  bars.y_label = "RMSE";
  bars.y_unit = "%";
  bars.x_categories = {"a", "i", "u", "y"};
  Series s;
  s.style = SeriesStyle::kBars;
  s.x = Linspace(4, 0.0, 3.0);
  s.y = Eigen::Vector4d(10, 20, 5, 15);
  s.color = Color{200, 0, 200};
  bars.series.push_back(s);
  figure.x_min = -0.5;
  figure.x_max = 3.5;
  Panel& scatter = figure.panels.emplace_back();
  Series points;
  points.style = SeriesStyle::kMarkers;
  points.x = Linspace(4, 0.0, 3.0);
  points.y = Eigen::Vector4d(1, 2, kNaN, 4);
  points.color = Color{0, 200, 200};
  scatter.series.push_back(points);
  std::vector<PanelLayout> layouts;
  const int w = 800, h = 600;
  const auto rgb = Render(figure, w, h, &layouts);
  const auto bar = layouts[0].ToPixel(1.0, 10.0);  // inside the 20-high bar of "i"
  EXPECT_TRUE(Near(At(rgb, w, bar[0], bar[1]), Color{200, 0, 200}));
  const auto above = layouts[0].ToPixel(2.0, 10.0);  // above the 5-high bar of "u"
  EXPECT_FALSE(Near(At(rgb, w, above[0], above[1]), Color{200, 0, 200}));
  const auto point = layouts[1].ToPixel(3.0, 4.0);
  EXPECT_TRUE(Near(At(rgb, w, point[0], point[1]), Color{0, 200, 200}));
}

TEST(Plot, ParamFigureMakesOnePanelPerMeasuredParameter) {
  NamedTrack measured;
  measured.label = "measured";
  measured.rate_hz = 100.0;
  measured.values = Eigen::MatrixXd::Constant(50, 4, 1.0);
  measured.values.col(2).setConstant(kNaN);  // ST not available
  const Figure figure = ParamFigure("t", {measured});
  ASSERT_EQ(figure.panels.size(), 3u);
  EXPECT_EQ(figure.panels[2].y_label, "JA");
  EXPECT_NEAR(figure.panels[0].series[0].x[49], 0.49, 1e-12);
}

TEST(Plot, SameFigureGivesIdenticalPngBytes) {
  testing::TempDir dir;
  WritePng(dir / "a.png", TwoPanels(), 640, 480);
  WritePng(dir / "b.png", TwoPanels(), 640, 480);
  EXPECT_EQ(ReadFile(dir / "a.png"), ReadFile(dir / "b.png"));
}

}  // namespace
}  // namespace labial::plot
