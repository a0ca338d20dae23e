// Text scanning shared by the scan readers: whitespace tokens, header lines, and numbers
// parsed from a whole token (std::from_chars: locale-independent, no allocation).
// Internal to calib::cloud.
#ifndef CALIB_CLOUD_SRC_TEXT_TOKENIZER_H_
#define CALIB_CLOUD_SRC_TEXT_TOKENIZER_H_

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace calib::cloud::internal {

// ' ', '\t', '\r', '\n', '\f', '\v' (the C locale's isspace, without the locale).
inline bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// `s` without leading and trailing whitespace.
std::string_view Strip(std::string_view s);

// Parses the whole of `token` as a double: a leading '+', "nan" and "inf" are accepted; a
// value too large for a double becomes +-infinity (so validation drops it as
// non-finite), one too small (below the smallest subnormal, e.g. 1e-400) becomes +-0.
// False when the token is empty or has anything after the number.
bool ParseDouble(std::string_view token, double* out);

// Parses the whole of `token` as a non-negative decimal integer; false on anything else,
// including a sign or a value above 2^64 - 1.
bool ParseUint64(std::string_view token, std::uint64_t* out);

// The whitespace-separated tokens of a text body, one at a time. The tokens are views
// into the text, which must outlive the tokenizer.
class Tokenizer {
 public:
  explicit Tokenizer(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}

  // The next token into `*token`; false at the end of the text.
  bool Next(std::string_view* token) {
    while (p_ < end_ && IsSpace(*p_)) ++p_;
    if (p_ >= end_) return false;
    const char* b = p_;
    while (p_ < end_ && !IsSpace(*p_)) ++p_;
    *token = std::string_view(b, static_cast<std::size_t>(p_ - b));
    return true;
  }

 private:
  const char* p_;
  const char* end_;
};

// All the whitespace-separated words of one line.
std::vector<std::string_view> Words(std::string_view line);

// A text header split from the binary or text body that follows it.
struct SplitText {
  std::vector<std::string_view> lines;  // header lines, without "\n" or "\r\n"
  std::size_t body_offset = 0;          // first byte after the last header line
};

// Splits `bytes` into header lines up to and including the first line for which
// `is_last(line)` is true. False when no line satisfies it (an incomplete header).
template <typename IsLast>
bool SplitHeader(std::string_view bytes, IsLast is_last, SplitText* out) {
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    std::size_t nl = bytes.find('\n', pos);
    const bool has_nl = nl != std::string_view::npos;
    if (!has_nl) nl = bytes.size();
    std::string_view line = bytes.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    out->lines.push_back(line);
    pos = has_nl ? nl + 1 : bytes.size();
    if (is_last(line)) {
      out->body_offset = pos;
      return true;
    }
  }
  return false;
}

}  // namespace calib::cloud::internal

#endif  // CALIB_CLOUD_SRC_TEXT_TOKENIZER_H_
