#include "server/auth/authorizer.h"

#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/strip.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"

namespace calib::server::auth {
namespace {

// "calib.v1.SessionService/CreateSession" for messages.
absl::string_view ShortMethod(absl::string_view method) {
  absl::ConsumePrefix(&method, "/");
  return method;
}

// The token of "Bearer TOKEN" (scheme case-insensitive), or nullopt.
std::optional<absl::string_view> BearerToken(absl::string_view value) {
  constexpr absl::string_view kScheme = "bearer ";
  if (value.size() <= kScheme.size() ||
      !absl::EqualsIgnoreCase(value.substr(0, kScheme.size()), kScheme)) {
    return std::nullopt;
  }
  absl::string_view token = absl::StripAsciiWhitespace(value.substr(kScheme.size()));
  if (token.empty()) return std::nullopt;
  return token;
}

}  // namespace

bool Caller::MaySeeSession(absl::string_view owner) const {
  return SeesAllSessions(role) || (!name.empty() && owner == name);
}

Authorizer::Authorizer(TokenSet tokens, std::vector<std::string> open_methods)
    : enabled_(true),
      open_methods_(std::move(open_methods)),
      tokens_(std::make_shared<const TokenSet>(std::move(tokens))) {}

std::optional<Caller> Authorizer::Identify(std::optional<absl::string_view> authorization) const {
  if (!enabled_ || !authorization.has_value()) return std::nullopt;
  const std::optional<absl::string_view> token = BearerToken(*authorization);
  if (!token.has_value()) return std::nullopt;
  std::shared_ptr<const TokenSet> tokens;
  {
    std::lock_guard<std::mutex> lock(mu_);
    tokens = tokens_;
  }
  const TokenEntry* entry = tokens->Find(*token);
  if (entry == nullptr) return std::nullopt;
  return Caller{entry->name, entry->role, true};
}

absl::StatusOr<Caller> Authorizer::Authorize(absl::string_view method,
                                             std::optional<absl::string_view> authorization) const {
  if (!enabled_) return Caller{};
  const std::optional<Caller> known = Identify(authorization);
  if (IsOpenMethod(method, open_methods_)) {
    // Open to anyone; a known token still names the caller (e.g. as a session's owner).
    return known.has_value() ? Caller{known->name, Role::kAdmin, true} : Caller{};
  }
  if (!authorization.has_value()) {
    return absl::UnauthenticatedError(absl::StrCat(
        ShortMethod(method),
        " needs a token: send the metadata 'authorization: Bearer TOKEN' (calibctl --token "
        "TOKEN or CALIB_TOKEN)"));
  }
  if (!BearerToken(*authorization).has_value()) {
    return absl::UnauthenticatedError(
        "the 'authorization' metadata is not 'Bearer TOKEN' (calibctl --token TOKEN or "
        "CALIB_TOKEN)");
  }
  if (!known.has_value()) {
    return absl::UnauthenticatedError(
        "the token is not known to this server: check calibctl --token / CALIB_TOKEN against "
        "the server's --auth-tokens file");
  }
  const MethodRule rule = RuleFor(method);
  if (known->role < rule.min_role) {
    return absl::PermissionDeniedError(
        absl::StrCat("token '", base::QuoteForMessage(known->name), "' has role ",
                     RoleName(known->role), ", which may not call ", ShortMethod(method),
                     " (needs role ", RoleName(rule.min_role), " or above)"));
  }
  return *known;
}

void Authorizer::ReplaceTokens(TokenSet tokens) {
  auto next = std::make_shared<const TokenSet>(std::move(tokens));
  std::lock_guard<std::mutex> lock(mu_);
  tokens_ = std::move(next);
}

absl::StatusOr<std::size_t> Authorizer::ReloadTokens(const std::string& path) {
  ASSIGN_OR_RETURN(TokenSet tokens, LoadTokenFile(path));
  const std::size_t n = tokens.size();
  ReplaceTokens(std::move(tokens));
  return n;
}

std::size_t Authorizer::token_count() const {
  std::lock_guard<std::mutex> lock(mu_);
  return tokens_->size();
}

absl::Status CheckSessionAccess(const Caller& caller, absl::string_view owner,
                                absl::string_view session_id, absl::string_view method) {
  if (caller.MaySeeSession(owner)) return absl::OkStatus();
  return absl::PermissionDeniedError(absl::StrCat(
      "token '", base::QuoteForMessage(caller.name), "' has role ", RoleName(caller.role),
      ", which may call ", ShortMethod(method), " only on the sessions it created; session '",
      base::QuoteForMessage(session_id), "' was created by another token"));
}

}  // namespace calib::server::auth
