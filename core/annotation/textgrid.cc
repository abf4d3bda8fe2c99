// Praat TextGrid, long and short text forms.
//
// Both forms are the same sequence of values; the long form adds labels ("xmin = ", "item [1]:")
// that Praat itself ignores. Like Praat, the reader keeps only numbers, strings in double quotes
// (a doubled quote "" is a quote), and flags in angle brackets (<exists>), and skips labels,
// bracketed indices and '!' comments.
#include <cctype>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "core/annotation/annotation.h"
#include "core/annotation/internal.h"
#include "core/error.h"

namespace labial {
namespace {

struct Token {
  enum Kind { kNumber, kString, kFlag, kEnd } kind = kEnd;
  std::string text;
  std::size_t line = 0;
};

class TextGridTokenizer {
 public:
  TextGridTokenizer(std::string_view text, const std::filesystem::path& file)
      : text_(text), file_(file) {}

  Token Next() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++pos_;
      } else if (c == '"') {
        return ReadString();
      } else if (c == '<') {
        return ReadFlag();
      } else if (c == '[') {
        SkipBracket();
      } else if (c == '!') {
        while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
      } else if (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.') {
        return ReadNumber();
      } else {
        SkipWord();
      }
    }
    Token end;
    end.kind = Token::kEnd;
    end.line = line_;
    return end;
  }

  std::size_t line() const { return line_; }

 private:
  static bool IsDelimiter(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '"' || c == '<' || c == '[' ||
           c == '!' || c == '\f' || c == '\v';
  }

  Token ReadString() {
    Token token;
    token.kind = Token::kString;
    token.line = line_;
    const std::size_t start_line = line_;
    ++pos_;  // opening quote
    while (true) {
      if (pos_ >= text_.size()) {
        throw DataError(file_, LinePlace(line_),
                        fmt::format("truncated file: the string opened on line {} has no closing "
                                    "'\"': expected a closing double quote",
                                    start_line));
      }
      const char c = text_[pos_];
      if (c == '"') {
        if (pos_ + 1 < text_.size() && text_[pos_ + 1] == '"') {
          token.text.push_back('"');
          pos_ += 2;
          continue;
        }
        ++pos_;
        return token;
      }
      if (c == '\n') ++line_;
      token.text.push_back(c);
      ++pos_;
    }
  }

  Token ReadFlag() {
    Token token;
    token.kind = Token::kFlag;
    token.line = line_;
    const std::size_t close = text_.find('>', pos_);
    const std::size_t newline = text_.find('\n', pos_);
    if (close == std::string_view::npos || (newline != std::string_view::npos && newline < close)) {
      throw DataError(file_, LinePlace(line_), "flag without '>': expected <exists> or <absent>");
    }
    token.text = std::string(text_.substr(pos_ + 1, close - pos_ - 1));
    pos_ = close + 1;
    return token;
  }

  void SkipBracket() {
    const std::size_t close = text_.find(']', pos_);
    const std::size_t newline = text_.find('\n', pos_);
    if (close == std::string_view::npos || (newline != std::string_view::npos && newline < close)) {
      throw DataError(file_, LinePlace(line_), "'[' without ']' on the same line: expected ']'");
    }
    pos_ = close + 1;
  }

  Token ReadNumber() {
    Token token;
    token.kind = Token::kNumber;
    token.line = line_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && !IsDelimiter(text_[pos_])) ++pos_;
    token.text = std::string(text_.substr(start, pos_ - start));
    return token;
  }

  void SkipWord() {
    while (pos_ < text_.size() && !IsDelimiter(text_[pos_])) ++pos_;
  }

  std::string_view text_;
  const std::filesystem::path& file_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
};

class TextGridParser {
 public:
  TextGridParser(std::string_view text, const std::filesystem::path& file)
      : tokens_(text, file), file_(file) {}

  Annotation Parse() {
    const Token type = Expect(Token::kString, "File type = \"ooTextFile\"");
    if (type.text != "ooTextFile" && type.text != "ooTextFile short") {
      if (type.text == "ooBinaryFile") {
        throw DataError(file_, LinePlace(type.line),
                        "binary TextGrid: expected a text TextGrid (save it from Praat as text)");
      }
      throw DataError(file_, LinePlace(type.line),
                      fmt::format("file type \"{}\": expected \"ooTextFile\"", type.text));
    }
    const Token object = Expect(Token::kString, "Object class = \"TextGrid\"");
    if (object.text != "TextGrid") {
      throw DataError(file_, LinePlace(object.line),
                      fmt::format("object class \"{}\": expected \"TextGrid\"", object.text));
    }
    Annotation annotation;
    annotation.xmin = Number("xmin of the TextGrid");
    annotation.xmax = Number("xmax of the TextGrid");
    const Token flag = Expect(Token::kFlag, "tiers? <exists>");
    if (flag.text == "absent") {  // no tiers: the time domain must still be valid
      ValidateAnnotation(annotation, file_);
      return annotation;
    }
    if (flag.text != "exists") {
      throw DataError(file_, LinePlace(flag.line),
                      fmt::format("flag <{}>: expected <exists> or <absent>", flag.text));
    }
    const std::size_t num_tiers = Count("size (the number of tiers)");
    for (std::size_t t = 0; t < num_tiers; ++t) annotation.tiers.push_back(ParseTier(t + 1));
    const Token extra = tokens_.Next();
    if (extra.kind != Token::kEnd) {
      throw DataError(file_, LinePlace(extra.line),
                      fmt::format("unexpected '{}' after the last of {} tiers: expected the end of "
                                  "the file (is 'size' right?)",
                                  extra.text, num_tiers));
    }
    ValidateAnnotation(annotation, file_);
    return annotation;
  }

 private:
  Tier ParseTier(std::size_t number) {
    const std::string where = fmt::format("tier {}", number);
    const Token kind =
        Expect(Token::kString, "class = \"IntervalTier\" or \"TextTier\" of " + where);
    Tier tier;
    if (kind.text == "TextTier") {
      tier.is_point_tier = true;
    } else if (kind.text != "IntervalTier") {
      throw DataError(
          file_, LinePlace(kind.line),
          fmt::format("tier class \"{}\": expected \"IntervalTier\" or \"TextTier\"", kind.text));
    }
    tier.name = Expect(Token::kString, "name of " + where).text;
    const std::string named = fmt::format("tier {} \"{}\"", number, tier.name);
    Number("xmin of " + named);
    Number("xmax of " + named);
    const std::size_t count = Count(
        fmt::format("the number of {} of {}", tier.is_point_tier ? "points" : "intervals", named));
    for (std::size_t i = 0; i < count; ++i) {
      Interval interval;
      if (tier.is_point_tier) {
        const std::string item = fmt::format("point {} of {}", i + 1, named);
        interval.start_s = interval.end_s = Number("number (time) of " + item);
        const Token mark = Expect(Token::kString, "mark (a string in double quotes) of " + item);
        interval.label = mark.text;
        interval.line = mark.line;
      } else {
        const std::string item = fmt::format("interval {} of {}", i + 1, named);
        interval.start_s = Number("xmin of " + item);
        interval.end_s = Number("xmax of " + item);
        const Token text = Expect(Token::kString, "text (a string in double quotes) of " + item);
        interval.label = text.text;
        interval.line = text.line;
      }
      tier.intervals.push_back(std::move(interval));
    }
    return tier;
  }

  Token Expect(Token::Kind kind, const std::string& what) {
    Token token = tokens_.Next();
    if (token.kind == Token::kEnd) {
      throw DataError(file_, LinePlace(token.line),
                      fmt::format("truncated file: expected {}, found the end of the file", what));
    }
    if (token.kind != kind) {
      const char* found = token.kind == Token::kNumber   ? "number"
                          : token.kind == Token::kString ? "string"
                                                         : "flag";
      throw DataError(file_, LinePlace(token.line),
                      fmt::format("expected {}, found the {} '{}'", what, found, token.text));
    }
    return token;
  }

  double Number(const std::string& what) {
    const Token token = Expect(Token::kNumber, what + " (a number)");
    double value = 0.0;
    if (!internal::ParseDouble(token.text, &value)) {
      throw DataError(
          file_, LinePlace(token.line),
          fmt::format("'{}' is not a number: expected {} (a number)", token.text, what));
    }
    return value;
  }

  std::size_t Count(const std::string& what) {
    const Token token = Expect(Token::kNumber, what + " (a whole number)");
    double value = 0.0;
    if (!internal::ParseDouble(token.text, &value) || value < 0 || value != std::floor(value) ||
        value > 1e9) {
      throw DataError(file_, LinePlace(token.line),
                      fmt::format("'{}': expected {} (a whole number >= 0)", token.text, what));
    }
    return static_cast<std::size_t>(value);
  }

  TextGridTokenizer tokens_;
  const std::filesystem::path& file_;
};

void AppendQuoted(std::string_view text, std::string* out) {
  out->push_back('"');
  for (const char c : text) {
    if (c == '"') out->push_back('"');
    out->push_back(c);
  }
  out->push_back('"');
}

}  // namespace

Annotation ParseTextGrid(std::string_view bytes, const std::filesystem::path& file) {
  if (bytes.empty()) {
    throw DataError(file, LinePlace(1),
                    "empty file: expected a Praat TextGrid (File type = \"ooTextFile\")");
  }
  const std::string text = DecodeTextToUtf8(bytes, file);
  TextGridParser parser(text, file);
  return parser.Parse();
}

std::string TextGridToBytes(const Annotation& annotation, TextEncoding encoding) {
  using internal::FormatDouble;
  double xmin = annotation.xmin;
  double xmax = annotation.xmax;
  for (const Tier& tier : annotation.tiers) {
    if (!tier.intervals.empty()) {
      xmin = std::min(xmin, tier.intervals.front().start_s);
      xmax = std::max(xmax, tier.intervals.back().end_s);
    }
  }
  std::string out;
  out += "File type = \"ooTextFile\"\nObject class = \"TextGrid\"\n\n";
  out += "xmin = " + FormatDouble(xmin) + " \n";
  out += "xmax = " + FormatDouble(xmax) + " \n";
  if (annotation.tiers.empty()) {
    out += "tiers? <absent> \n";
  } else {
    out += "tiers? <exists> \n";
    out += fmt::format("size = {} \nitem []: \n", annotation.tiers.size());
  }
  for (std::size_t t = 0; t < annotation.tiers.size(); ++t) {
    const Tier& tier = annotation.tiers[t];
    out += fmt::format("    item [{}]:\n", t + 1);
    out += tier.is_point_tier ? "        class = \"TextTier\" \n"
                              : "        class = \"IntervalTier\" \n";
    out += "        name = ";
    AppendQuoted(tier.name, &out);
    out += " \n";
    out += "        xmin = " + FormatDouble(xmin) + " \n";
    out += "        xmax = " + FormatDouble(xmax) + " \n";
    if (tier.is_point_tier) {
      out += fmt::format("        points: size = {} \n", tier.intervals.size());
      for (std::size_t i = 0; i < tier.intervals.size(); ++i) {
        out += fmt::format("        points [{}]:\n", i + 1);
        out += "            number = " + FormatDouble(tier.intervals[i].start_s) + " \n";
        out += "            mark = ";
        AppendQuoted(tier.intervals[i].label, &out);
        out += " \n";
      }
      continue;
    }
    // Praat's interval tiers cover [xmin, xmax] without gaps: fill gaps with empty intervals.
    // A gap within the readers' time tolerance is closed instead (its filler would be an interval
    // of zero length, which no reader takes: fuzz_textgrid found one).
    constexpr double kGapTolerance = 1e-9;  // s, the validation's tolerance
    std::vector<Interval> filled;
    double cursor = xmin;
    for (const Interval& interval : tier.intervals) {
      Interval copy = interval;
      if (interval.start_s > cursor + kGapTolerance) {
        Interval gap;
        gap.start_s = cursor;
        gap.end_s = interval.start_s;
        filled.push_back(gap);
      } else {
        copy.start_s = cursor;  // within ValidateTier's tolerance
      }
      filled.push_back(copy);
      cursor = copy.end_s;
    }
    if (xmax > cursor + kGapTolerance) {
      Interval gap;
      gap.start_s = cursor;
      gap.end_s = xmax;
      filled.push_back(gap);
    } else if (!filled.empty()) {
      filled.back().end_s = std::max(filled.back().end_s, xmax);
    }
    out += fmt::format("        intervals: size = {} \n", filled.size());
    for (std::size_t i = 0; i < filled.size(); ++i) {
      out += fmt::format("        intervals [{}]:\n", i + 1);
      out += "            xmin = " + FormatDouble(filled[i].start_s) + " \n";
      out += "            xmax = " + FormatDouble(filled[i].end_s) + " \n";
      out += "            text = ";
      AppendQuoted(filled[i].label, &out);
      out += " \n";
    }
  }
  if (encoding == TextEncoding::kUtf16BigEndian) return internal::Utf8ToUtf16BigEndianWithBom(out);
  return out;
}

}  // namespace labial
