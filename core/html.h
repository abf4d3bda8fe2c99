// Text helpers for the self-contained HTML pages labial writes (the run report, the evaluation
// page): escaping, and base64 for images embedded as data: URIs.
#ifndef LABIAL_CORE_HTML_H_
#define LABIAL_CORE_HTML_H_

#include <string>
#include <string_view>

namespace labial {

// Escapes & < > " so that text shows as written in element content and attribute values.
std::string EscapeHtml(std::string_view text);

// RFC 4648 base64 (standard alphabet, '=' padding).
std::string Base64(std::string_view bytes);

}  // namespace labial

#endif  // LABIAL_CORE_HTML_H_
