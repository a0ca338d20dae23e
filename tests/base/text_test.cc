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

TEST(CutUtf8, CutsAtACharacterBoundary) {
  const std::string text = "ab\xc3\xa9\xe2\x82\xac";  // "abé€": 2 + 2 + 3 bytes
  EXPECT_EQ(CutUtf8(text, 100), text);
  EXPECT_EQ(CutUtf8(text, 7), text);
  EXPECT_EQ(CutUtf8(text, 4), "ab\xc3\xa9");
  EXPECT_EQ(CutUtf8(text, 3), "ab");          // not half of the e-acute
  EXPECT_EQ(CutUtf8(text, 6), "ab\xc3\xa9");  // not two thirds of the euro sign
  EXPECT_EQ(CutUtf8(text, 0), "");
}

}  // namespace
}  // namespace calib::base
