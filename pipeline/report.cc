#include "pipeline/report.h"

#include <regex>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/html.h"

namespace labial::pipeline {

namespace {

// A figure ("0.579", "-1.2 .. 8.9", "21.69 %", "0.6 s", "-"): right-aligned in tables, text left.
bool IsFigure(const std::string& cell) {
  static const std::regex figure(
      R"(-|[-+]?[0-9][0-9.,]*( \.\. [-+]?[0-9][0-9.,]*)?( ?(%|s|mm|px|1/s))?)");
  return std::regex_match(cell, figure);
}

}  // namespace

Report::Report(std::string title) : title_(std::move(title)) {}

void Report::Heading(std::string_view text) {
  body_ += fmt::format("<h2>{}</h2>\n", EscapeHtml(text));
}

void Report::Subheading(std::string_view text) {
  body_ += fmt::format("<h3>{}</h3>\n", EscapeHtml(text));
}

void Report::Paragraph(std::string_view text) {
  body_ += fmt::format("<p>{}</p>\n", EscapeHtml(text));
}

void Report::Preformatted(std::string_view text) {
  body_ += fmt::format("<pre>{}</pre>\n", EscapeHtml(text));
}

void Report::Table(const std::vector<std::string>& header,
                   const std::vector<std::vector<std::string>>& rows) {
  body_ += "<table>\n<tr>";
  for (const auto& cell : header) body_ += fmt::format("<th>{}</th>", EscapeHtml(cell));
  body_ += "</tr>\n";
  for (const auto& row : rows) {
    body_ += "<tr>";
    for (const auto& cell : row) {
      body_ += IsFigure(cell) ? "<td class=\"n\">" : "<td>";
      body_ += EscapeHtml(cell) + "</td>";
    }
    body_ += "</tr>\n";
  }
  body_ += "</table>\n";
}

void Report::Image(const std::filesystem::path& path, std::string_view caption) {
  body_ += fmt::format(
      "<figure><img alt=\"{0}\" src=\"data:image/png;base64,{1}\"><figcaption>{0}</figcaption>"
      "</figure>\n",
      EscapeHtml(caption), Base64(ReadFile(path)));
}

void Report::Video(const std::filesystem::path& path, std::string_view caption) {
  body_ += fmt::format(
      "<figure><video controls loop autoplay muted src=\"data:video/webm;base64,{1}\"></video>"
      "<figcaption>{0}</figcaption></figure>\n",
      EscapeHtml(caption), Base64(ReadFile(path)));
}

std::string Report::Html() const {
  return fmt::format(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{0}</title>\n"
      "<style>\nbody {{ font-family: sans-serif; max-width: 1250px; margin: 2em auto; color: #222; "
      "}}\n"
      "table {{ border-collapse: collapse; margin: 1em 0; }}\n"
      "th, td {{ border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; }}\n"
      "th {{ background: #eee; }} td.n {{ text-align: right; font-variant-numeric: tabular-nums; "
      "}}\n"
      "img, video {{ max-width: 100%; }} figure {{ margin: 1em 0; }}\n"
      "figcaption {{ color: #555; font-size: 0.9em; }}\n"
      "pre {{ background: #f6f6f6; padding: 0.6em; overflow-x: auto; }}\n</style>\n</head>\n"
      "<body>\n<h1>{0}</h1>\n{1}</body>\n</html>\n",
      EscapeHtml(title_), body_);
}

void Report::Write(const std::filesystem::path& path) const { WriteFileAtomically(path, Html()); }

}  // namespace labial::pipeline
