// Authorizer: the gRPC-free decision of calibd's token authentication. Given the method
// being called and the value of the caller's `authorization` metadata, it returns who
// calls (a Caller) or the UNAUTHENTICATED / PERMISSION_DENIED status to answer with.
// The gRPC glue is server/auth/auth_interceptor.h.
#ifndef CALIB_SERVER_AUTH_AUTHORIZER_H_
#define CALIB_SERVER_AUTH_AUTHORIZER_H_

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "server/auth/policy.h"
#include "server/auth/token_file.h"

namespace calib::server::auth {

// Who calls. With authentication off, or on an open method, `name` is empty and the
// caller has every right (as without --auth-tokens).
struct Caller {
  std::string name;  // the token's name from the token file ("" = anonymous)
  Role role = Role::kAdmin;
  bool authenticated = false;  // a token was presented and is known

  // Whether this caller may read and write a session created by `owner` (a token name;
  // "" for sessions made without authentication): always, except a kCell token on a
  // session that another token (or nobody) created.
  bool MaySeeSession(absl::string_view owner) const;
};

class Authorizer {
 public:
  // Authentication off: every call is allowed, as an anonymous caller.
  Authorizer() = default;
  // Authentication on with `tokens`; calls of `open_methods` (see IsOpenMethod) need no
  // token.
  Authorizer(TokenSet tokens, std::vector<std::string> open_methods);

  bool enabled() const { return enabled_; }

  // The caller of `method` (a full gRPC method name) given the value of its
  // `authorization` metadata (nullopt when absent). Errors, none of which contains the
  // token:
  //   UNAUTHENTICATED   no metadata, not "Bearer TOKEN", or a token not in the set;
  //   PERMISSION_DENIED the token's role is below the method's (names role and method).
  absl::StatusOr<Caller> Authorize(absl::string_view method,
                                   std::optional<absl::string_view> authorization) const;

  // The caller named by a known token in `authorization`, whatever the method (for the
  // audit line of a refused call); nullopt when there is none or authentication is off.
  std::optional<Caller> Identify(std::optional<absl::string_view> authorization) const;

  // Replaces the token set (e.g. on SIGHUP). Calls in flight keep their Caller.
  void ReplaceTokens(TokenSet tokens);
  // Loads `path` and replaces the tokens; on any error the old tokens stay and the error
  // is returned. Returns the number of tokens loaded.
  absl::StatusOr<std::size_t> ReloadTokens(const std::string& path);
  std::size_t token_count() const;

 private:
  bool enabled_ = false;
  std::vector<std::string> open_methods_;
  mutable std::mutex mu_;  // std, not absl: TSan sees it (sync.h)
  std::shared_ptr<const TokenSet> tokens_ ABSL_GUARDED_BY(mu_) = std::make_shared<TokenSet>();
};

// PERMISSION_DENIED, naming the caller's token and role, the method and the session, when
// !caller.MaySeeSession(owner).
absl::Status CheckSessionAccess(const Caller& caller, absl::string_view owner,
                                absl::string_view session_id, absl::string_view method);

}  // namespace calib::server::auth

#endif  // CALIB_SERVER_AUTH_AUTHORIZER_H_
