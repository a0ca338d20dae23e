#include "calib/base/text.h"

#include <gtest/gtest.h>

#include <string>

namespace calib::base {
namespace {

TEST(QuoteForMessage, ShortPrintableTextIsUnchanged) {
  EXPECT_EQ(QuoteForMessage("session-42"), "session-42");
}

TEST(QuoteForMessage, ControlCharactersCannotBreakALogLine) {
  const std::string q = QuoteForMessage("a\nINFO forged\r\x1b[31m");
  EXPECT_EQ(q.find('\n'), std::string::npos);
  EXPECT_EQ(q.find('\r'), std::string::npos);
  EXPECT_EQ(q.find('\x1b'), std::string::npos);
  EXPECT_EQ(q, "a\\nINFO forged\\r\\x1b[31m");
}

TEST(QuoteForMessage, LongTextIsCutAndSaysHowLongItWas) {
  const std::string id(9000, 'x');
  const std::string q = QuoteForMessage(id, 16);
  EXPECT_EQ(q, std::string(16, 'x') + "... (9000 bytes)");
  EXPECT_EQ(QuoteForMessage(std::string(16, 'y'), 16), std::string(16, 'y'));  // boundary
}

}  // namespace
}  // namespace calib::base
