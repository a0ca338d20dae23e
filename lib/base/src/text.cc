#include "calib/base/text.h"

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

namespace calib::base {

std::string QuoteForMessage(absl::string_view text, std::size_t max_bytes) {
  const bool cut = text.size() > max_bytes;
  std::string out = absl::CHexEscape(cut ? text.substr(0, max_bytes) : text);
  if (cut) absl::StrAppend(&out, "... (", text.size(), " bytes)");
  return out;
}

}  // namespace calib::base
