#ifndef LABIAL_PIPELINE_REPORT_H_
#define LABIAL_PIPELINE_REPORT_H_

// A self-contained HTML report: one file that a browser opens as it is, with every image (PNG) and
// video (WebM) embedded as a data URI, so it can be mailed or archived alone.
//
//   Report report("spk01: labial run");
//   report.Heading("Evaluation");
//   report.Table({"parameter", "RMSE %", "r"}, rows);
//   report.Image("evaluation/s01.png", "s01: predicted against measured");
//   report.Write(out_dir / "report" / "index.html");

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace labial::pipeline {

class Report {
 public:
  explicit Report(std::string title);

  void Heading(std::string_view text);       // a section, <h2>
  void Subheading(std::string_view text);    // <h3>
  void Paragraph(std::string_view text);     // escaped text
  void Preformatted(std::string_view text);  // <pre>, escaped
  void Table(const std::vector<std::string>& header,
             const std::vector<std::vector<std::string>>& rows);
  // Embeds the PNG at `path`; throws DataError naming it when it cannot be read.
  void Image(const std::filesystem::path& path, std::string_view caption);
  // Embeds the WebM video at `path`.
  void Video(const std::filesystem::path& path, std::string_view caption);

  std::string Html() const;
  // Writes Html() atomically.
  void Write(const std::filesystem::path& path) const;

 private:
  std::string title_;
  std::string body_;
};

}  // namespace labial::pipeline

#endif  // LABIAL_PIPELINE_REPORT_H_
