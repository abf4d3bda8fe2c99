#ifndef LABIAL_PLOT_PLOT_H_
#define LABIAL_PLOT_PLOT_H_

// PNG figures for reports, drawn with OpenCV (antialiased lines and text): multi-panel time plots
// (one panel per parameter, shared time axis), several series per panel with a legend, phone
// labels as vertical boundaries with their text along the time axis; plus scatter and bar panels.
// NaN samples break a line (gaps are never joined). Files are written atomically.
//
//   plot::Figure figure;
//   figure.title = "vcv_apa: measured vs predicted";
//   for (LabialParam p : kAllLabialParams) {
//     plot::Panel& panel = figure.panels.emplace_back();
//     panel.y_label = LabialParamName(p);
//     panel.y_unit = "mm";
//     panel.series.push_back({.label = "measured", .x = t, .y = measured.col(p)});
//     panel.series.push_back({.label = "predicted", .x = t, .y = predicted.col(p),
//                             .dashed = true});
//   }
//   figure.phones = {{0.00, 0.12, "a"}, {0.12, 0.21, "p"}, {0.21, 0.40, "a"}};
//   plot::WritePng("apa.png", figure, 1200, 900);

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace labial::plot {

// 8-bit RGB.
struct Color {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Color&) const = default;
};

// The default cycle (Tableau 10: blue, orange, green, red, purple, brown, pink, grey, olive, cyan),
// used for series without a colour, in order.
Color DefaultColor(std::size_t index);

enum class SeriesStyle {
  kLine,     // polyline, broken at NaN
  kMarkers,  // a small filled circle per finite point (scatter)
  kBars,     // vertical bars from the panel's baseline (0, or the y range bottom) to y
  kSteps,    // piecewise constant: y[i] held from x[i] to x[i+1]
};

struct Series {
  std::string label;           // legend text; empty: not in the legend
  Eigen::VectorXd x;           // same length as y; for time panels, seconds
  Eigen::VectorXd y;           // NaN = gap
  std::optional<Color> color;  // default: DefaultColor(index in panel)
  bool dashed = false;
  double line_width = 2.0;  // px (at the figure's size)
  SeriesStyle style = SeriesStyle::kLine;
};

// A horizontal reference line (a target value, an isolated-vowel mean).
struct HLine {
  double y = 0.0;
  std::string label;           // drawn at the right end; may be empty
  std::optional<Color> color;  // default grey
  bool dashed = true;
};

struct Panel {
  std::string y_label;  // e.g. "LA"
  std::string y_unit;   // e.g. "mm"; axis reads "LA (mm)"
  std::vector<Series> series;
  std::vector<HLine> hlines;
  // Axis range; nullopt: from the data (finite values) with 5 % margins.
  std::optional<double> y_min, y_max;
  bool legend = true;  // legend box in the top-right corner when some series has a label
  // Category names for a bar panel's x axis (x = 0, 1, 2 ... at tick positions); empty: numeric.
  std::vector<std::string> x_categories;
};

// One phone of the segmentation, drawn as boundaries (dotted vertical lines through every panel)
// with the label centred between them below the time axis.
struct PhoneMark {
  double start_s = 0.0;
  double end_s = 0.0;
  std::string label;  // ASCII is drawn as is; other UTF-8 is drawn as '?' (Hershey fonts)
};

struct Figure {
  std::string title;
  std::vector<Panel> panels;  // stacked top to bottom, sharing the x axis
  std::string x_label = "time";
  std::string x_unit = "s";
  // Shared x range; nullopt: from all series (and phones) without margins.
  std::optional<double> x_min, x_max;
  std::vector<PhoneMark> phones;
  Color background{255, 255, 255};
};

// Where a panel's plotting area ended up, and the data ranges it shows: for tests and for drawing
// overlays.
struct PanelLayout {
  int left = 0, top = 0, right = 0, bottom = 0;  // plotting area in pixels (inclusive)
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  // Pixel of a data point (column, row).
  std::array<double, 2> ToPixel(double x, double y) const;
};

// Renders the figure into an RGB image of width x height pixels, row-major, 3 bytes per pixel
// (R, G, B). Returns the layout of every panel in `layouts` when non-null. Throws UsageError for a
// figure without panels, sizes below 200 x 150, or series whose x and y lengths differ.
std::vector<std::uint8_t> Render(const Figure& figure, int width, int height,
                                 std::vector<PanelLayout>* layouts = nullptr);

// Renders and writes a PNG atomically. Throws DataError naming the file when it cannot be written.
void WritePng(const std::filesystem::path& path, const Figure& figure, int width, int height,
              std::vector<PanelLayout>* layouts = nullptr);

// Convenience: a time-plot figure of up to four parameter columns (frames x 4 in LabialParam
// order, NaN gaps) of several named tracks sampled at rate_hz from start_s; one panel per column
// that has a finite value in any track; panel labels "LA" ... with unit "mm".
struct NamedTrack {
  std::string label;
  double rate_hz = 0.0;
  double start_s = 0.0;
  Eigen::MatrixXd values;  // frames x 4
  bool dashed = false;
};
Figure ParamFigure(const std::string& title, const std::vector<NamedTrack>& tracks,
                   const std::vector<PhoneMark>& phones = {});

}  // namespace labial::plot

#endif  // LABIAL_PLOT_PLOT_H_
