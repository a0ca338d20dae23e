#include "server/auth/token_file.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>

#include "absl/container/flat_hash_set.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "calib/base/file.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "server/auth/sha256.h"

namespace calib::server::auth {
namespace {

constexpr std::size_t kMaxNameLength = 64;

bool IsNameChar(char c) { return absl::ascii_isalnum(c) || c == '.' || c == '_' || c == '-'; }

absl::Status Bad(const std::string& where, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(where, ": ", what));
}

absl::StatusOr<TokenEntry> ParseEntry(const YAML::Node& node, const std::string& where) {
  if (!node.IsMap()) return Bad(where, "must be a map with keys name, role, sha256");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    if (key != "name" && key != "role" && key != "sha256") {
      return Bad(where, absl::StrCat("unknown key '", base::QuoteForMessage(key, 32),
                                     "' (keys: name, role, sha256)"));
    }
  }
  TokenEntry entry;
  entry.name = node["name"] ? node["name"].as<std::string>() : "";
  if (entry.name.empty() || entry.name.size() > kMaxNameLength ||
      !std::all_of(entry.name.begin(), entry.name.end(), IsNameChar)) {
    return Bad(where, absl::StrCat("name '", base::QuoteForMessage(entry.name, 32),
                                   "' must be 1 to 64 characters of A-Z a-z 0-9 . _ -"));
  }
  if (!node["role"]) return Bad(where, "role is missing (cell, engineer or admin)");
  absl::StatusOr<Role> role = ParseRole(node["role"].as<std::string>());
  if (!role.ok()) return Bad(where, role.status().message());
  entry.role = *role;
  entry.sha256_hex = node["sha256"] ? absl::AsciiStrToLower(node["sha256"].as<std::string>()) : "";
  if (entry.sha256_hex.size() != 64 ||
      !std::all_of(entry.sha256_hex.begin(), entry.sha256_hex.end(), absl::ascii_isxdigit)) {
    return Bad(where,
               "sha256 must be the 64 hex digits of the token's SHA-256 (printf %s TOKEN | "
               "sha256sum), never the token itself");
  }
  return entry;
}

}  // namespace

const TokenEntry* TokenSet::Find(absl::string_view token) const {
  if (token.empty()) return nullptr;
  const auto it = by_hash_.find(Sha256Hex(token));
  return it == by_hash_.end() ? nullptr : &it->second;
}

absl::StatusOr<TokenSet> ParseTokenNode(const YAML::Node& root, const std::string& origin) {
  if (!root.IsMap() || !root["tokens"] ||
      !(root["tokens"].IsSequence() || root["tokens"].IsNull())) {
    return Bad(origin, "expected a map with a list 'tokens' of {name, role, sha256}");
  }
  for (const auto& kv : root) {
    if (kv.first.as<std::string>() != "tokens") {
      return Bad(origin, absl::StrCat("unknown key '",
                                      base::QuoteForMessage(kv.first.as<std::string>(), 32),
                                      "' (the only key is 'tokens')"));
    }
  }
  TokenSet set;
  absl::flat_hash_set<std::string> names;
  int index = 0;
  for (const YAML::Node& node : root["tokens"]) {
    const std::string where = absl::StrCat(origin, ": tokens[", index++, "]");
    ASSIGN_OR_RETURN(TokenEntry entry, ParseEntry(node, where));
    if (!names.insert(entry.name).second) {
      return Bad(where, absl::StrCat("name '", entry.name, "' is used twice"));
    }
    const std::string hash = entry.sha256_hex;
    if (!set.by_hash_.emplace(hash, std::move(entry)).second) {
      return Bad(where, "the same sha256 (the same token) is listed twice");
    }
  }
  return set;
}

absl::StatusOr<TokenSet> ParseTokenYaml(const std::string& yaml_text, const std::string& origin) {
  // yaml-cpp throws on bad YAML and on non-scalar values where strings are expected.
  try {
    return ParseTokenNode(YAML::Load(yaml_text), origin);
  } catch (const YAML::Exception& e) {
    return Bad(origin,
               absl::StrCat("not valid YAML or not a string where one is expected: ", e.what()));
  }
}

absl::StatusOr<TokenSet> LoadTokenFile(const std::string& path) {
  ASSIGN_OR_RETURN(const std::string text, base::ReadFileToString(path, "token file"));
  return ParseTokenYaml(text, path);
}

}  // namespace calib::server::auth
