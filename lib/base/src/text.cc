#include "calib/base/text.h"

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace calib::base {

std::string QuoteForMessage(absl::string_view text, std::size_t max_bytes) {
  const bool cut = text.size() > max_bytes;
  std::string out = absl::CHexEscape(cut ? text.substr(0, max_bytes) : text);
  if (cut) absl::StrAppend(&out, "... (", text.size(), " bytes)");
  return out;
}

std::string CutUtf8(absl::string_view text, std::size_t max_bytes) {
  if (text.size() <= max_bytes) return std::string(text);
  std::size_t n = max_bytes;
  while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0) == 0x80) --n;  // continuation
  return std::string(text.substr(0, n));
}

std::string RoundTripDecimal(double v) { return absl::StrFormat("%.17g", v); }

}  // namespace calib::base
