// Shared by the tests of server/web: the bearer tokens of the tests (a tokens file of any
// of them) and HTML compared without its timestamps. Header-only.
#ifndef CALIB_TESTS_SERVER_WEB_WEB_TEST_UTIL_H_
#define CALIB_TESTS_SERVER_WEB_WEB_TEST_UTIL_H_

#include <initializer_list>
#include <regex>
#include <string>
#include <string_view>

namespace calib::server::testutil {

// A token of the tests: its entry in a tokens file and the secret a client sends. The
// SHA-256 of each secret was computed with sha256sum(1), independently of calibd's hashing.
struct TestToken {
  std::string_view name;
  std::string_view role;
  std::string_view secret;
  std::string_view sha256;
};
inline constexpr TestToken kEngineerToken = {
    "eng-1", "engineer", "engineer-secret-1",
    "8c2ba5084d209e88ef90f337fefe9bcf6799b0d8af73a32af6ec7b1300b2ef54"};
inline constexpr TestToken kCellToken = {
    "cell-07", "cell", "cell-secret-2",
    "eb38557233c59da2678193d43648662f5e6f5f56b7fd0468bb0dbd4ffbf3e965"};
inline constexpr TestToken kAdminToken = {
    "boss", "admin", "admin-secret-3",
    "57ed99c004d0a5fedec135055639665edd3c73129a2d235e89ae25cd12efe880"};

// A tokens file (calibd's --auth-tokens, auth::ParseTokenYaml) of `tokens`, in order.
inline std::string TokensYaml(std::initializer_list<TestToken> tokens) {
  std::string yaml = "tokens:\n";
  for (const TestToken& t : tokens) {
    yaml.append("  - name: ").append(t.name).append("\n    role: ").append(t.role);
    yaml.append("\n    sha256: ").append(t.sha256).append("\n");
  }
  return yaml;
}

// `html` without its ISO timestamps (the report's "report generated" is the time of
// rendering, to the second).
inline std::string WithoutTimes(const std::string& html) {
  static const std::regex kTime("[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}Z");
  return std::regex_replace(html, kTime, "TIME");
}

}  // namespace calib::server::testutil

#endif  // CALIB_TESTS_SERVER_WEB_WEB_TEST_UTIL_H_
