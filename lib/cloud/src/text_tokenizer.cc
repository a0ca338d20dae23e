// See text_tokenizer.h.
#include "text_tokenizer.h"

#include <charconv>
#include <cstdint>
#include <limits>
#include <system_error>

namespace calib::cloud::internal {

std::string_view Strip(std::string_view s) {
  while (!s.empty() && IsSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsSpace(s.back())) s.remove_suffix(1);
  return s;
}

namespace {

// For a decimal number that std::from_chars found out of double's range: true when its
// magnitude is below 1 (so it underflowed), false when above (it overflowed). Only the
// position of the first significant digit and the exponent matter: out of range means
// the magnitude is below 1e-300 or above 1e300, far from 1 either way.
bool MagnitudeBelowOne(std::string_view number) {
  std::size_t i = 0;
  if (i < number.size() && (number[i] == '-' || number[i] == '+')) ++i;
  bool seen_digit = false;
  bool after_point = false;
  std::int64_t leading_zeros_after_point = 0;
  std::int64_t integer_digits = 0;
  for (; i < number.size() && number[i] != 'e' && number[i] != 'E'; ++i) {
    const char c = number[i];
    if (c == '.') {
      after_point = true;
    } else if (!seen_digit && c == '0') {
      if (after_point) ++leading_zeros_after_point;
    } else {
      seen_digit = true;
      if (!after_point) ++integer_digits;
    }
  }
  // The decimal exponent of the first significant digit, before the 'e' part.
  const std::int64_t lead =
      integer_digits > 0 ? integer_digits - 1 : -(leading_zeros_after_point + 1);
  std::int64_t exponent = 0;
  bool negative_exponent = false;
  if (i < number.size()) ++i;  // 'e' or 'E'
  if (i < number.size() && (number[i] == '-' || number[i] == '+')) {
    negative_exponent = number[i] == '-';
    ++i;
  }
  // Saturates far beyond any token's length (so beyond any |lead|): it then decides alone.
  for (; i < number.size() && exponent < 1'000'000'000'000'000; ++i)
    exponent = exponent * 10 + (number[i] - '0');
  if (negative_exponent) exponent = -exponent;
  return lead + exponent < 0;
}

}  // namespace

bool ParseDouble(std::string_view token, double* out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, *out);
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves *out unchanged out of range: an underflow reads as a signed zero
    // (what strtod gives), an overflow as a signed infinity (dropped by validation).
    const bool negative = token.front() == '-';
    const std::string_view number(token.data(), static_cast<std::size_t>(ptr - token.data()));
    const double magnitude =
        MagnitudeBelowOne(number) ? 0.0 : std::numeric_limits<double>::infinity();
    *out = negative ? -magnitude : magnitude;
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
