// See text_tokenizer.h.
#include "text_tokenizer.h"

#include <charconv>
#include <limits>
#include <system_error>

namespace calib::cloud::internal {

std::string_view Strip(std::string_view s) {
  while (!s.empty() && IsSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsSpace(s.back())) s.remove_suffix(1);
  return s;
}

bool ParseDouble(std::string_view token, double* out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, *out);
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves *out unchanged on overflow; keep the sign, make it huge.
    *out = token.front() == '-' ? -std::numeric_limits<double>::infinity()
                                : std::numeric_limits<double>::infinity();
    return ptr == end;
  }
  return ec == std::errc() && ptr == end;
}

bool ParseUint64(std::string_view token, std::uint64_t* out) {
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, *out);
  return ec == std::errc() && ptr == end;
}

std::vector<std::string_view> Words(std::string_view line) {
  std::vector<std::string_view> words;
  Tokenizer tok(line);
  std::string_view w;
  while (tok.Next(&w)) words.push_back(w);
  return words;
}

}  // namespace calib::cloud::internal
