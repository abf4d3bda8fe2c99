#include "pipeline/report.h"

#include <gtest/gtest.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/html.h"
#include "core/testing/testing.h"
#include "pipeline/lip_animation.h"

namespace labial::pipeline {
namespace {

TEST(Report, EscapesTextAndEmbedsImages) {
  testing::TempDir dir;
  WriteFileAtomically(dir / "a.png", "PNGDATA");
  Report report("a <b> & c");
  report.Heading("Eval");
  report.Table({"param", "r"}, {{"LA", "0.9"}});
  report.Image(dir / "a.png", "plot");
  const std::string html = report.Html();
  EXPECT_NE(html.find("<title>a &lt;b&gt; &amp; c</title>"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64," + Base64("PNGDATA")), std::string::npos);
  EXPECT_NE(html.find("<td>LA</td><td class=\"n\">0.9</td>"), std::string::npos);
  EXPECT_THROW(report.Image(dir / "missing.png", "x"), DataError);
}

TEST(Report, FiguresAreRightAlignedAndTextLeft) {
  Report report("t");
  report.Table({"a", "b", "c", "d", "e", "f"},
               {{"ingested", "21.69 %", "-1.2 .. 8.9", "0.6 s", "-", "RMSE 21.69 % of range"}});
  EXPECT_NE(report.Html().find("<td>ingested</td><td class=\"n\">21.69 %</td>"
                               "<td class=\"n\">-1.2 .. 8.9</td><td class=\"n\">0.6 s</td>"
                               "<td class=\"n\">-</td><td>RMSE 21.69 % of range</td>"),
            std::string::npos)
      << report.Html();
}

ParamTracks Sweep(double rate, int frames) {
  ParamTracks p;
  p.rate_hz = rate;
  p.values.resize(frames, 4);
  for (int f = 0; f < frames; ++f) {
    const double t = f / rate;
    p.values.row(f) << 8.0 + 8.0 * std::sin(6.0 * t), 2.0 * std::sin(3.0 * t),
        -3.0 * std::sin(3.0 * t), 4.0 * std::sin(5.0 * t);
  }
  return p;
}

TEST(LipAnimation, WritesAVideoOfTheSharedSpan) {
  testing::TempDir dir;
  const auto path = dir / "lips.webm";
  ParamTracks predicted = Sweep(120.0, 240);
  predicted.available[2] = false;  // drawn at neutral
  WriteLipAnimation(path, {{"measured", Sweep(120.0, 360)}, {"predicted", predicted}},
                    {{0.0, 1.0, "a"}, {1.0, 2.0, "p"}});
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_GT(std::filesystem::file_size(path), 1000u);
  const std::string bytes = ReadFile(path);
  // The EBML magic of a Matroska/WebM file.
  EXPECT_EQ(bytes.substr(0, 4), std::string("\x1A\x45\xDF\xA3", 4));
  // Nothing else is left in the folder.
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            1);
  EXPECT_THROW(WriteLipAnimation(dir / "none.webm", {}, {}), UsageError);
}

}  // namespace
}  // namespace labial::pipeline
