// Which binds are exposed, and the warnings calibd prints for them.
#include "server/auth/exposure.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace calib::server::auth {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

TEST(ExposureTest, LoopbackBindsAreNotExposed) {
  for (const char* bind : {"127.0.0.1", "127.1.2.3", "::1", "[::1]", "localhost"}) {
    EXPECT_TRUE(IsLoopbackBind(bind)) << bind;
    EXPECT_THAT(ExposureWarnings(bind, false, false), IsEmpty()) << bind;
  }
  for (const char* bind : {"0.0.0.0", "::", "10.0.0.7", "calibd.factory", "128.0.0.1"}) {
    EXPECT_FALSE(IsLoopbackBind(bind)) << bind;
  }
}

TEST(ExposureTest, OneWarningPerMissingProtection) {
  EXPECT_THAT(ExposureWarnings("0.0.0.0", true, true), IsEmpty());
  EXPECT_THAT(ExposureWarnings("0.0.0.0", false, true),
              ElementsAre(HasSubstr("0.0.0.0 without TLS")));
  EXPECT_THAT(ExposureWarnings("0.0.0.0", true, false),
              ElementsAre(HasSubstr("without authentication")));
  EXPECT_EQ(ExposureWarnings("::", false, false).size(), 2u);
}

}  // namespace
}  // namespace calib::server::auth
