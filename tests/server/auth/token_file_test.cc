// The token file parser and the SHA-256 helper.
#include "server/auth/token_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "server/auth/sha256.h"

namespace calib::server::auth {
namespace {

using ::testing::HasSubstr;

// FIPS 180-2 / NIST example digests (independent of OpenSSL).
TEST(Sha256HexTest, MatchesPublishedDigests) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex("test"), "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08");
}

constexpr char kTestHash[] = "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08";

TEST(TokenFileTest, ParsesEntriesAndFindsThemByTheTokenNotTheHash) {
  const std::string yaml = std::string(R"(tokens:
  - name: cell-07
    role: cell
    sha256: )") + kTestHash +
                           R"(
  - name: eng.1
    role: engineer
    sha256: BA7816BF8F01CFEA414140DE5DAE2223B00361A396177A9CB410FF61F20015AD
)";
  absl::StatusOr<TokenSet> set = ParseTokenYaml(yaml, "tokens.yaml");
  ASSERT_TRUE(set.ok()) << set.status();
  EXPECT_EQ(set->size(), 2u);
  const TokenEntry* cell = set->Find("test");
  ASSERT_NE(cell, nullptr);
  EXPECT_EQ(cell->name, "cell-07");
  EXPECT_EQ(cell->role, Role::kCell);
  const TokenEntry* engineer = set->Find("abc");  // upper-case hex in the file
  ASSERT_NE(engineer, nullptr);
  EXPECT_EQ(engineer->role, Role::kEngineer);
  EXPECT_EQ(set->Find("Test"), nullptr);
  EXPECT_EQ(set->Find(kTestHash), nullptr);  // the hash is not a token
  EXPECT_EQ(set->Find(""), nullptr);
}

TEST(TokenFileTest, AnEmptyListIsValid) {
  absl::StatusOr<TokenSet> set = ParseTokenYaml("tokens: []\n", "t.yaml");
  ASSERT_TRUE(set.ok()) << set.status();
  EXPECT_EQ(set->size(), 0u);
}

struct BadFile {
  const char* yaml;
  const char* message_part;
};

class BadTokenFileTest : public ::testing::TestWithParam<BadFile> {};

TEST_P(BadTokenFileTest, IsInvalidArgumentNamingTheProblem) {
  absl::StatusOr<TokenSet> set = ParseTokenYaml(GetParam().yaml, "t.yaml");
  ASSERT_FALSE(set.ok());
  EXPECT_EQ(set.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(set.status().message(), HasSubstr("t.yaml"));
  EXPECT_THAT(set.status().message(), HasSubstr(GetParam().message_part));
}

#define HASH "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08"
INSTANTIATE_TEST_SUITE_P(
    Cases, BadTokenFileTest,
    ::testing::Values(
        BadFile{"tokens: [", "not valid YAML"}, BadFile{"users: []", "list 'tokens'"},
        BadFile{"tokens: []\nextra: 1", "unknown key 'extra'"},
        BadFile{"tokens: [7]", "tokens[0]: must be a map"},
        BadFile{"tokens:\n  - {name: a, role: cell, sha256: " HASH ", pw: x}", "unknown key 'pw'"},
        BadFile{"tokens:\n  - {role: cell, sha256: " HASH "}", "tokens[0]: name"},
        BadFile{"tokens:\n  - {name: 'a b', role: cell, sha256: " HASH "}", "name 'a b'"},
        BadFile{"tokens:\n  - {name: a, sha256: " HASH "}", "role is missing"},
        BadFile{"tokens:\n  - {name: a, role: root, sha256: " HASH "}", "role 'root'"},
        BadFile{"tokens:\n  - {name: a, role: cell, sha256: test}", "64 hex digits"},
        BadFile{"tokens:\n  - {name: a, role: cell, sha256: " HASH "}\n"
                "  - {name: a, role: admin, sha256: " HASH "0}",
                "tokens[1]: sha256"},
        BadFile{"tokens:\n  - {name: a, role: cell, sha256: " HASH "}\n"
                "  - {name: a, role: admin, sha256: "
                "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad}",
                "tokens[1]: name 'a' is used twice"},
        BadFile{"tokens:\n  - {name: a, role: cell, sha256: " HASH "}\n"
                "  - {name: b, role: admin, sha256: " HASH "}",
                "tokens[1]: the same sha256"},
        BadFile{"tokens:\n  - {name: [x], role: cell, sha256: " HASH "}", "not a string"}));
#undef HASH

TEST(TokenFileTest, MissingFileIsNotFound) {
  absl::StatusOr<TokenSet> set = LoadTokenFile("/nonexistent/calib-tokens.yaml");
  EXPECT_EQ(set.status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace calib::server::auth
