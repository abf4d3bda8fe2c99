#include "plot/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/atomic_file.h"
#include "core/error.h"

namespace labial::plot {
namespace {

constexpr int kShift = 4;  // sub-pixel bits for antialiased drawing
constexpr double kShiftScale = 1 << kShift;
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

cv::Scalar Bgr(const Color& c) { return cv::Scalar(c.b, c.g, c.r); }

const Color kAxisColor{60, 60, 60};
const Color kGridColor{225, 225, 225};
const Color kTextColor{30, 30, 30};
const Color kPhoneColor{120, 120, 170};
const Color kHLineColor{140, 140, 140};

// Hershey fonts are ASCII: every other UTF-8 code point becomes '?'.
std::string Ascii(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      out += (c >= 0x20 ? static_cast<char>(c) : ' ');
    } else if ((c & 0xC0) != 0x80) {
      out += '?';  // a lead byte; continuation bytes are dropped
    }
  }
  return out;
}

struct Style {
  double k = 1.0;  // scale of fonts and margins with the figure size
  double font = 0.45;
  int thickness = 1;
  int TextHeight() const {
    int baseline = 0;
    return cv::getTextSize("Ag", kFont, font, thickness, &baseline).height + baseline;
  }
};

cv::Size TextSize(const std::string& text, const Style& style, double scale = 1.0) {
  int baseline = 0;
  cv::Size size = cv::getTextSize(text, kFont, style.font * scale, style.thickness, &baseline);
  size.height += baseline;
  return size;
}

// Draws text with its top-left corner at `origin`.
void Text(cv::Mat& image, const std::string& text, cv::Point origin, const Style& style,
          const Color& color, double scale = 1.0) {
  int baseline = 0;
  const cv::Size size =
      cv::getTextSize(text, kFont, style.font * scale, style.thickness, &baseline);
  cv::putText(image, text, cv::Point(origin.x, origin.y + size.height), kFont, style.font * scale,
              Bgr(color), style.thickness, cv::LINE_AA);
}

// Text rotated 90 degrees counter-clockwise, centred on `centre`.
void VerticalText(cv::Mat& image, const std::string& text, cv::Point centre, const Style& style,
                  const Color& color, const Color& background) {
  const cv::Size size = TextSize(text, style);
  cv::Mat label(size.height + 2, size.width + 2, CV_8UC3, Bgr(background));
  Text(label, text, cv::Point(1, 1), style, color);
  cv::Mat rotated;
  cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect target(centre.x - rotated.cols / 2, centre.y - rotated.rows / 2, rotated.cols,
                  rotated.rows);
  target &= cv::Rect(0, 0, image.cols, image.rows);
  if (target.area() <= 0) return;
  rotated(cv::Rect(0, 0, target.width, target.height)).copyTo(image(target));
}

cv::Point Fixed(double x, double y) {
  return cv::Point(static_cast<int>(std::lround(x * kShiftScale)),
                   static_cast<int>(std::lround(y * kShiftScale)));
}

void Line(cv::Mat& image, double x0, double y0, double x1, double y1, const Color& color,
          double width) {
  const int thickness = std::max(1, static_cast<int>(std::lround(width)));
  cv::line(image, Fixed(x0, y0), Fixed(x1, y1), Bgr(color), thickness, cv::LINE_AA, kShift);
}

// A polyline of pixel points, solid or dashed (the dash pattern runs on along the polyline).
void Polyline(cv::Mat& image, const std::vector<cv::Point2d>& points, const Color& color,
              double width, bool dashed, double dash_on, double dash_off) {
  if (points.size() == 1) {
    cv::circle(image, Fixed(points[0].x, points[0].y), static_cast<int>(width * kShiftScale),
               Bgr(color), cv::FILLED, cv::LINE_AA, kShift);
    return;
  }
  double phase = 0.0;  // distance into the current on+off period
  const double period = dash_on + dash_off;
  for (std::size_t i = 1; i < points.size(); ++i) {
    const cv::Point2d a = points[i - 1], b = points[i];
    if (!dashed) {
      Line(image, a.x, a.y, b.x, b.y, color, width);
      continue;
    }
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    double at = 0.0;
    while (at < length) {
      const bool on = phase < dash_on;
      const double step = std::min(length - at, on ? dash_on - phase : period - phase);
      if (on) {
        const double t0 = at / length, t1 = (at + step) / length;
        Line(image, a.x + (b.x - a.x) * t0, a.y + (b.y - a.y) * t0, a.x + (b.x - a.x) * t1,
             a.y + (b.y - a.y) * t1, color, width);
      }
      at += step;
      phase += step;
      if (phase >= period - 1e-9) phase = 0.0;
    }
  }
}

// "Nice" tick positions covering [lo, hi].
std::vector<double> Ticks(double lo, double hi, int target, double* step_out) {
  const double range = hi - lo;
  const double raw = range / std::max(1, target);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) {
    ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
    if (ticks.size() > 100) break;
  }
  *step_out = step;
  return ticks;
}

std::string TickLabel(double value, double step) {
  const int decimals = std::clamp(static_cast<int>(-std::floor(std::log10(step) + 1e-9)), 0, 6);
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

void FiniteRange(const Eigen::VectorXd& v, double* lo, double* hi) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (std::isfinite(v[i])) {
      *lo = std::min(*lo, v[i]);
      *hi = std::max(*hi, v[i]);
    }
  }
}

void Widen(double* lo, double* hi) {
  if (!(*lo <= *hi)) {
    *lo = 0.0;
    *hi = 1.0;
  } else if (*hi - *lo < 1e-12 * std::max(1.0, std::abs(*lo))) {
    const double pad = std::max(0.5, 0.05 * std::abs(*lo));
    *lo -= pad;
    *hi += pad;
  }
}

void CheckFigure(const Figure& figure, int width, int height) {
  if (figure.panels.empty()) throw UsageError("plot: a figure needs at least one panel");
  if (width < 200 || height < 150) {
    throw UsageError("plot: figure size " + std::to_string(width) + "x" + std::to_string(height) +
                     " is below 200x150");
  }
  for (const Panel& panel : figure.panels) {
    for (const Series& s : panel.series) {
      if (s.x.size() != s.y.size()) {
        throw UsageError("plot: series '" + s.label + "' has " + std::to_string(s.x.size()) +
                         " x values but " + std::to_string(s.y.size()) + " y values");
      }
    }
  }
  if (figure.x_min && figure.x_max && !(*figure.x_min < *figure.x_max)) {
    throw UsageError("plot: x_min must be below x_max");
  }
}

void DrawSeries(cv::Mat& image, const Series& series, const Color& color, const PanelLayout& L,
                const Style& style) {
  const double width = series.line_width * style.k;
  const Eigen::Index n = series.x.size();
  const cv::Rect area(L.left, L.top, L.right - L.left + 1, L.bottom - L.top + 1);
  cv::Mat roi = image(area);
  auto pixel = [&](double x, double y) {
    const auto p = L.ToPixel(x, y);
    return cv::Point2d(p[0] - L.left, p[1] - L.top);
  };
  auto finite = [&](Eigen::Index i) {
    return std::isfinite(series.x[i]) && std::isfinite(series.y[i]);
  };
  switch (series.style) {
    case SeriesStyle::kLine:
    case SeriesStyle::kSteps: {
      std::vector<cv::Point2d> run;
      auto flush = [&] {
        if (!run.empty())
          Polyline(roi, run, color, width, series.dashed, 10 * style.k, 8 * style.k);
        run.clear();
      };
      for (Eigen::Index i = 0; i < n; ++i) {
        if (!finite(i)) {
          flush();  // a gap: never joined
          continue;
        }
        if (series.style == SeriesStyle::kSteps && !run.empty()) {
          run.push_back(pixel(series.x[i], series.y[i - 1]));
        }
        run.push_back(pixel(series.x[i], series.y[i]));
        if (series.style == SeriesStyle::kSteps && i + 1 < n && !finite(i + 1) && i > 0) {
          // The last held value of a run extends by one sample step.
          const double dx = series.x[i] - series.x[i - 1];
          run.push_back(pixel(series.x[i] + dx, series.y[i]));
        }
      }
      flush();
      break;
    }
    case SeriesStyle::kMarkers: {
      for (Eigen::Index i = 0; i < n; ++i) {
        if (!finite(i)) continue;
        const cv::Point2d p = pixel(series.x[i], series.y[i]);
        cv::circle(roi, Fixed(p.x, p.y), static_cast<int>(std::max(2.0, 1.6 * width) * kShiftScale),
                   Bgr(color), cv::FILLED, cv::LINE_AA, kShift);
      }
      break;
    }
    case SeriesStyle::kBars: {
      double spacing = std::numeric_limits<double>::infinity();
      for (Eigen::Index i = 1; i < n; ++i) {
        spacing =
            std::min(spacing, std::abs(pixel(series.x[i], 0).x - pixel(series.x[i - 1], 0).x));
      }
      if (!std::isfinite(spacing)) spacing = (L.right - L.left) * 0.5;
      const double half = std::max(1.0, 0.4 * spacing);
      const double base = std::clamp(0.0, L.y_min, L.y_max);
      for (Eigen::Index i = 0; i < n; ++i) {
        if (!finite(i)) continue;
        const cv::Point2d top = pixel(series.x[i], series.y[i]);
        const cv::Point2d bottom = pixel(series.x[i], base);
        cv::rectangle(roi,
                      cv::Point(static_cast<int>(std::lround(top.x - half)),
                                static_cast<int>(std::lround(std::min(top.y, bottom.y)))),
                      cv::Point(static_cast<int>(std::lround(top.x + half)),
                                static_cast<int>(std::lround(std::max(top.y, bottom.y)))),
                      Bgr(color), cv::FILLED);
      }
      break;
    }
  }
}

void DrawLegend(cv::Mat& image, const Panel& panel, const PanelLayout& L, const Style& style) {
  std::vector<std::size_t> entries;
  for (std::size_t i = 0; i < panel.series.size(); ++i) {
    if (!panel.series[i].label.empty()) entries.push_back(i);
  }
  if (!panel.legend || entries.empty()) return;
  const int line_h = style.TextHeight() + static_cast<int>(4 * style.k);
  const int sample = static_cast<int>(28 * style.k);
  int text_w = 0;
  for (std::size_t i : entries) {
    text_w = std::max(text_w, TextSize(Ascii(panel.series[i].label), style).width);
  }
  const int pad = static_cast<int>(6 * style.k);
  const int box_w = pad * 3 + sample + text_w;
  const int box_h = pad * 2 + line_h * static_cast<int>(entries.size());
  const cv::Rect box(L.right - box_w - pad, L.top + pad, box_w, box_h);
  if (box.x <= L.left || box.y + box.height >= L.bottom) return;  // panel too small
  cv::rectangle(image, box, cv::Scalar(255, 255, 255), cv::FILLED);
  cv::rectangle(image, box, Bgr(kGridColor), 1);
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const Series& s = panel.series[entries[k]];
    const Color color = s.color.value_or(DefaultColor(entries[k]));
    const int y = box.y + pad + static_cast<int>(k) * line_h;
    const double mid = y + line_h / 2.0;
    if (s.style == SeriesStyle::kMarkers) {
      cv::circle(image, Fixed(box.x + pad + sample / 2.0, mid),
                 static_cast<int>(3 * style.k * kShiftScale), Bgr(color), cv::FILLED, cv::LINE_AA,
                 kShift);
    } else if (s.style == SeriesStyle::kBars) {
      cv::rectangle(image, cv::Rect(box.x + pad, y + 2, sample, line_h - 4), Bgr(color),
                    cv::FILLED);
    } else {
      Polyline(image, {{box.x + pad + 0.0, mid}, {box.x + pad + sample + 0.0, mid}}, color,
               s.line_width * style.k, s.dashed, 10 * style.k, 8 * style.k);
    }
    Text(image, Ascii(s.label), cv::Point(box.x + 2 * pad + sample, y + 2), style, kTextColor);
  }
}

}  // namespace

Color DefaultColor(std::size_t index) {
  static const Color kCycle[10] = {
      {31, 119, 180}, {255, 127, 14},  {44, 160, 44},   {214, 39, 40},  {148, 103, 189},
      {140, 86, 75},  {227, 119, 194}, {127, 127, 127}, {188, 189, 34}, {23, 190, 207}};
  return kCycle[index % 10];
}

std::array<double, 2> PanelLayout::ToPixel(double x, double y) const {
  const double col = left + (x - x_min) / (x_max - x_min) * (right - left);
  const double row = bottom - (y - y_min) / (y_max - y_min) * (bottom - top);
  return {col, row};
}

namespace {

Style MakeStyle(int width, int height) {
  Style style;
  style.k = std::clamp(std::min(width / 1000.0, height / 700.0), 0.6, 3.0);
  style.font = 0.45 * style.k;
  style.thickness = std::max(1, static_cast<int>(std::lround(style.k)));
  return style;
}

// The time (x) range every panel shares: the series' and the phones', unless the figure fixes it.
std::array<double, 2> SharedXRange(const Figure& figure) {
  double x_lo = std::numeric_limits<double>::infinity(), x_hi = -x_lo;
  for (const Panel& panel : figure.panels) {
    for (const Series& s : panel.series) FiniteRange(s.x, &x_lo, &x_hi);
  }
  for (const PhoneMark& p : figure.phones) {
    if (std::isfinite(p.start_s)) x_lo = std::min(x_lo, p.start_s);
    if (std::isfinite(p.end_s)) x_hi = std::max(x_hi, p.end_s);
  }
  if (figure.x_min) x_lo = *figure.x_min;
  if (figure.x_max) x_hi = *figure.x_max;
  Widen(&x_lo, &x_hi);
  return {x_lo, x_hi};
}

// The figure's vertical layout: title, panels one under the other, the shared axis below.
struct FrameLayout {
  int text_h = 0;
  int pad = 0;
  int title_h = 0;
  int phone_row = 0;  // height of the phone labels' row (0 without phones)
  int left = 0;
  int right = 0;
  int gap = 0;  // between panels
  int panel_h = 0;
  double x_lo = 0, x_hi = 1;
};

std::string YLabel(const Panel& panel) {
  std::string label = Ascii(panel.y_label);
  if (!panel.y_unit.empty()) label += " (" + Ascii(panel.y_unit) + ")";
  return label;
}

FrameLayout LayOut(const Figure& figure, const Style& style, int width, int height) {
  FrameLayout f;
  f.text_h = style.TextHeight();
  f.pad = static_cast<int>(8 * style.k);
  f.title_h = figure.title.empty() ? f.pad : f.text_h * 2 + f.pad;
  f.phone_row = figure.phones.empty() ? 0 : f.text_h + 2 * f.pad;
  const int bottom_h = f.phone_row + f.text_h * 2 + 3 * f.pad;  // tick labels + axis label
  int y_label_w = 0;
  for (const Panel& panel : figure.panels) {
    y_label_w = std::max(y_label_w, YLabel(panel).empty() ? 0 : f.text_h + f.pad);
  }
  f.left = y_label_w + static_cast<int>(58 * style.k);
  f.right = width - static_cast<int>(20 * style.k);
  f.gap = static_cast<int>(14 * style.k);
  const int panels = static_cast<int>(figure.panels.size());
  const int available = height - f.title_h - bottom_h - f.gap * (panels - 1);
  if (available < 20 * panels || f.right - f.left < 40) {
    throw UsageError("plot: figure " + std::to_string(width) + "x" + std::to_string(height) +
                     " is too small for " + std::to_string(panels) + " panels");
  }
  f.panel_h = available / panels;
  const std::array<double, 2> x = SharedXRange(figure);
  f.x_lo = x[0];
  f.x_hi = x[1];
  return f;
}

void DrawTitle(cv::Mat& image, const Figure& figure, const FrameLayout& f, const Style& style) {
  if (figure.title.empty()) return;
  const std::string title = Ascii(figure.title);
  const cv::Size size = TextSize(title, style, 1.3);
  Text(image, title, cv::Point(std::max(0, (image.cols - size.width) / 2), f.pad), style,
       kTextColor, 1.3);
}

// Panel p's place and its y range: its series and lines, 0 for bars, 5 % margins, unless fixed.
PanelLayout LayOutPanel(const Panel& panel, int p, const FrameLayout& f) {
  PanelLayout L;
  L.left = f.left;
  L.right = f.right;
  L.top = f.title_h + p * (f.panel_h + f.gap);
  L.bottom = L.top + f.panel_h - 1;
  L.x_min = f.x_lo;
  L.x_max = f.x_hi;
  double y_lo = std::numeric_limits<double>::infinity(), y_hi = -y_lo;
  for (const Series& s : panel.series) FiniteRange(s.y, &y_lo, &y_hi);
  for (const HLine& h : panel.hlines) {
    if (std::isfinite(h.y)) {
      y_lo = std::min(y_lo, h.y);
      y_hi = std::max(y_hi, h.y);
    }
  }
  const bool bars = std::any_of(panel.series.begin(), panel.series.end(),
                                [](const Series& s) { return s.style == SeriesStyle::kBars; });
  if (bars && y_lo <= y_hi) {
    y_lo = std::min(y_lo, 0.0);
    y_hi = std::max(y_hi, 0.0);
  }
  Widen(&y_lo, &y_hi);
  const double margin = 0.05 * (y_hi - y_lo);
  L.y_min = panel.y_min.value_or(y_lo - margin);
  L.y_max = panel.y_max.value_or(y_hi + margin);
  if (!(L.y_min < L.y_max)) Widen(&L.y_min, &L.y_max);
  return L;
}

// The y grid with its tick labels, and the x grid (time panels).
void DrawGrid(cv::Mat& image, const Panel& panel, const PanelLayout& L, const FrameLayout& f,
              const std::vector<double>& x_ticks, const Style& style) {
  double y_step = 1.0;
  const std::vector<double> y_ticks = Ticks(L.y_min, L.y_max, std::max(2, f.panel_h / 45), &y_step);
  for (double t : y_ticks) {
    const double row = L.ToPixel(f.x_lo, t)[1];
    Line(image, L.left, row, L.right, row, kGridColor, 1);
    Line(image, L.left - 5 * style.k, row, L.left, row, kAxisColor, 1);
    const std::string label = TickLabel(t, y_step);
    const cv::Size size = TextSize(label, style);
    Text(image, label,
         cv::Point(L.left - static_cast<int>(8 * style.k) - size.width,
                   static_cast<int>(row) - size.height / 2),
         style, kTextColor);
  }
  if (panel.x_categories.empty()) {
    for (double t : x_ticks) {
      const double col = L.ToPixel(t, L.y_min)[0];
      Line(image, col, L.top, col, L.bottom, kGridColor, 1);
    }
  }
}

// Phone boundaries, dotted, through the panel.
void DrawPhoneBoundaries(cv::Mat& image, const Figure& figure, const PanelLayout& L,
                         const FrameLayout& f, const Style& style) {
  for (const PhoneMark& phone : figure.phones) {
    for (double t : {phone.start_s, phone.end_s}) {
      if (!std::isfinite(t) || t < f.x_lo || t > f.x_hi) continue;
      const double col = L.ToPixel(t, 0)[0];
      Polyline(image, {{col, L.top + 0.0}, {col, L.bottom + 0.0}}, kPhoneColor, 1, true,
               2 * style.k, 3 * style.k);
    }
  }
}

void DrawHLines(cv::Mat& image, const Panel& panel, const PanelLayout& L, const FrameLayout& f,
                const Style& style) {
  for (const HLine& h : panel.hlines) {
    if (!std::isfinite(h.y) || h.y < L.y_min || h.y > L.y_max) continue;
    const double row = L.ToPixel(f.x_lo, h.y)[1];
    const Color color = h.color.value_or(kHLineColor);
    Polyline(image, {{L.left + 0.0, row}, {L.right + 0.0, row}}, color, 1, h.dashed, 6 * style.k,
             4 * style.k);
    if (!h.label.empty()) {
      const std::string label = Ascii(h.label);
      const cv::Size size = TextSize(label, style, 0.85);
      Text(image, label,
           cv::Point(L.right - size.width - 4, static_cast<int>(row) - size.height - 1), style,
           color, 0.85);
    }
  }
}

// One panel: grid, phone boundaries, reference lines, series, frame, legend, y label.
void DrawPanel(cv::Mat& image, const Figure& figure, const Panel& panel, const PanelLayout& L,
               const FrameLayout& f, const std::vector<double>& x_ticks, const Style& style) {
  DrawGrid(image, panel, L, f, x_ticks, style);
  DrawPhoneBoundaries(image, figure, L, f, style);
  DrawHLines(image, panel, L, f, style);
  for (std::size_t i = 0; i < panel.series.size(); ++i) {
    const Series& s = panel.series[i];
    DrawSeries(image, s, s.color.value_or(DefaultColor(i)), L, style);
  }
  cv::rectangle(image, cv::Point(L.left, L.top), cv::Point(L.right, L.bottom), Bgr(kAxisColor), 1);
  DrawLegend(image, panel, L, style);
  const std::string label = YLabel(panel);
  if (!label.empty()) {
    VerticalText(image, label, cv::Point(f.pad + f.text_h / 2, (L.top + L.bottom) / 2), style,
                 kTextColor, figure.background);
  }
}

// The shared x axis's labels under the last panel (categories or ticks), from `row`.
void DrawXTickLabels(cv::Mat& image, const Panel& last_panel, const PanelLayout& last,
                     const FrameLayout& f, const std::vector<double>& x_ticks, double x_step,
                     int row, const Style& style) {
  if (!last_panel.x_categories.empty()) {
    for (std::size_t i = 0; i < last_panel.x_categories.size(); ++i) {
      const double x = static_cast<double>(i);
      if (x < f.x_lo || x > f.x_hi) continue;
      const std::string label = Ascii(last_panel.x_categories[i]);
      const cv::Size size = TextSize(label, style);
      Text(image, label, cv::Point(static_cast<int>(last.ToPixel(x, 0)[0]) - size.width / 2, row),
           style, kTextColor);
    }
    return;
  }
  for (double t : x_ticks) {
    const double col = last.ToPixel(t, last.y_min)[0];
    Line(image, col, last.bottom, col, last.bottom + 5 * style.k, kAxisColor, 1);
    const std::string label = TickLabel(t, x_step);
    const cv::Size size = TextSize(label, style);
    Text(image, label,
         cv::Point(static_cast<int>(col) - size.width / 2, row + static_cast<int>(3 * style.k)),
         style, kTextColor);
  }
}

// Phone labels, centred between their boundaries, in the row from `row`.
void DrawPhoneLabels(cv::Mat& image, const Figure& figure, const PanelLayout& last,
                     const FrameLayout& f, int row, const Style& style) {
  for (const PhoneMark& phone : figure.phones) {
    const double a = std::max(phone.start_s, f.x_lo), b = std::min(phone.end_s, f.x_hi);
    if (!(a < b) || phone.label.empty()) continue;
    const std::string label = Ascii(phone.label);
    const cv::Size size = TextSize(label, style);
    const double centre = last.ToPixel((a + b) / 2, 0)[0];
    Text(image, label, cv::Point(static_cast<int>(centre) - size.width / 2, row), style,
         kPhoneColor);
    for (double t : {phone.start_s, phone.end_s}) {
      if (t < f.x_lo || t > f.x_hi) continue;
      const double col = last.ToPixel(t, 0)[0];
      Line(image, col, row - 2, col, row + f.text_h + 2, kPhoneColor, 1);
    }
  }
}

// Under the last panel: tick labels, phone labels, the x label.
void DrawXAxis(cv::Mat& image, const Figure& figure, const PanelLayout& last, const FrameLayout& f,
               const std::vector<double>& x_ticks, double x_step, const Style& style) {
  int row = last.bottom + static_cast<int>(4 * style.k);
  DrawXTickLabels(image, figure.panels.back(), last, f, x_ticks, x_step, row, style);
  row += f.text_h + f.pad;
  if (!figure.phones.empty()) {
    DrawPhoneLabels(image, figure, last, f, row, style);
    row += f.phone_row;
  }
  std::string x_label = Ascii(figure.x_label);
  if (!figure.x_unit.empty()) x_label += " (" + Ascii(figure.x_unit) + ")";
  if (!x_label.empty()) {
    const cv::Size size = TextSize(x_label, style);
    Text(image, x_label,
         cv::Point((last.left + last.right - size.width) / 2,
                   std::min(row, image.rows - size.height - 2)),
         style, kTextColor);
  }
}

}  // namespace

std::vector<std::uint8_t> Render(const Figure& figure, int width, int height,
                                 std::vector<PanelLayout>* layouts) {
  CheckFigure(figure, width, height);
  const Style style = MakeStyle(width, height);
  cv::Mat image(height, width, CV_8UC3, Bgr(figure.background));
  const FrameLayout f = LayOut(figure, style, width, height);
  DrawTitle(image, figure, f, style);
  double x_step = 1.0;
  const std::vector<double> x_ticks =
      Ticks(f.x_lo, f.x_hi, std::max(3, (f.right - f.left) / 110), &x_step);
  std::vector<PanelLayout> out_layouts;
  for (int p = 0; p < static_cast<int>(figure.panels.size()); ++p) {
    const Panel& panel = figure.panels[static_cast<std::size_t>(p)];
    const PanelLayout L = LayOutPanel(panel, p, f);
    DrawPanel(image, figure, panel, L, f, x_ticks, style);
    out_layouts.push_back(L);
  }
  DrawXAxis(image, figure, out_layouts.back(), f, x_ticks, x_step, style);
  if (layouts) *layouts = out_layouts;
  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  return std::vector<std::uint8_t>(rgb.data, rgb.data + rgb.total() * rgb.elemSize());
}

void WritePng(const std::filesystem::path& path, const Figure& figure, int width, int height,
              std::vector<PanelLayout>* layouts) {
  std::vector<std::uint8_t> rgb = Render(figure, width, height, layouts);
  cv::Mat image(height, width, CV_8UC3, rgb.data());
  cv::Mat bgr;
  cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", bgr, png)) throw DataError(path, "", "cannot encode the PNG");
  WriteFileAtomically(path,
                      std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

Figure ParamFigure(const std::string& title, const std::vector<NamedTrack>& tracks,
                   const std::vector<PhoneMark>& phones) {
  static const char* kNames[4] = {"LA", "PR", "ST", "JA"};
  Figure figure;
  figure.title = title;
  figure.phones = phones;
  for (int c = 0; c < 4; ++c) {
    Panel panel;
    panel.y_label = kNames[c];
    panel.y_unit = "mm";
    bool any = false;
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      const NamedTrack& t = tracks[i];
      if (t.values.cols() <= c || t.rate_hz <= 0) continue;
      Series s;
      s.label = t.label;
      s.dashed = t.dashed;
      s.color = DefaultColor(i);  // the same track keeps its colour in every panel
      s.y = t.values.col(c);
      s.x.resize(s.y.size());
      for (Eigen::Index f = 0; f < s.y.size(); ++f) s.x[f] = t.start_s + f / t.rate_hz;
      any = any || s.y.array().isFinite().any();
      panel.series.push_back(std::move(s));
    }
    if (any) figure.panels.push_back(std::move(panel));
  }
  return figure;
}

}  // namespace labial::plot
