// The --auth-tokens file: named tokens with a role, stored as SHA-256 hashes.
//
//   tokens:
//     - name: cell-07        # shows in the audit log; [A-Za-z0-9._-], 1..64 characters
//       role: cell           # cell | engineer | admin
//       sha256: 9f86d08...   # hex SHA-256 of the token's bytes (64 hex digits)
//
// Make a token and its line with e.g. `t=$(openssl rand -hex 32); printf %s "$t" |
// sha256sum`. The plain token is never stored by calibd.
#ifndef CALIB_SERVER_AUTH_TOKEN_FILE_H_
#define CALIB_SERVER_AUTH_TOKEN_FILE_H_

#include <cstddef>
#include <string>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/auth/policy.h"

namespace YAML {
class Node;
}  // namespace YAML

namespace calib::server::auth {

struct TokenEntry {
  std::string name;
  Role role = Role::kCell;
  std::string sha256_hex;  // lower case
};

// An immutable set of tokens, looked up by the hash of a presented token.
class TokenSet {
 public:
  TokenSet() = default;
  // The entry whose hash is SHA-256(token), or nullptr.
  const TokenEntry* Find(absl::string_view token) const;
  std::size_t size() const { return by_hash_.size(); }

 private:
  friend absl::StatusOr<TokenSet> ParseTokenNode(const YAML::Node& root, const std::string& origin);
  absl::flat_hash_map<std::string, TokenEntry> by_hash_;
};

// Parses the YAML above. InvalidArgument naming `origin`, the entry's index and the field
// for: not YAML, no `tokens` list, an unknown key, a missing or bad name / role / sha256,
// a name or hash used twice. An empty list is valid (only open methods can be called).
absl::StatusOr<TokenSet> ParseTokenYaml(const std::string& yaml_text, const std::string& origin);
// Reads and parses the file. NotFound when it cannot be read.
absl::StatusOr<TokenSet> LoadTokenFile(const std::string& path);

}  // namespace calib::server::auth

#endif  // CALIB_SERVER_AUTH_TOKEN_FILE_H_
