// Early-return helpers for absl::Status / absl::StatusOr<T>, the error values every calib
// library returns at its boundary (no exceptions cross a library API).
//
//   absl::Status Load(const std::string& path) {
//     RETURN_IF_ERROR(CheckPath(path));
//     ASSIGN_OR_RETURN(const std::string text, ReadFile(path));
//     ASSIGN_OR_RETURN(model_, ParseModel(text));
//     return absl::OkStatus();
//   }
//
// RETURN_IF_ERROR(expr): `expr` is an absl::Status or an absl::StatusOr<T>; when it is not
// OK the enclosing function returns its status (the enclosing function returns
// absl::Status or any absl::StatusOr<U>).
// ASSIGN_OR_RETURN(lhs, expr): `expr` is an absl::StatusOr<T>; when it is OK its value is
// moved into `lhs` (a declaration such as `auto x` or an existing lvalue), otherwise the
// enclosing function returns its status. `lhs` must not contain an unparenthesised comma.
#ifndef CALIB_BASE_STATUS_MACROS_H_
#define CALIB_BASE_STATUS_MACROS_H_

#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace calib::base::internal {

inline const absl::Status& AsStatus(const absl::Status& s) { return s; }
template <typename T>
const absl::Status& AsStatus(const absl::StatusOr<T>& s) {
  return s.status();
}

}  // namespace calib::base::internal

#define CALIB_STATUS_MACROS_CONCAT_INNER_(a, b) a##b
#define CALIB_STATUS_MACROS_CONCAT_(a, b) CALIB_STATUS_MACROS_CONCAT_INNER_(a, b)

#define CALIB_RETURN_IF_ERROR_IMPL_(tmp, expr)                    \
  do {                                                            \
    const auto& tmp = (expr);                                     \
    if (!tmp.ok()) return ::calib::base::internal::AsStatus(tmp); \
  } while (false)

// The temporary's name carries __LINE__, so a RETURN_IF_ERROR inside a lambda inside
// another RETURN_IF_ERROR does not shadow (-Wshadow).
#define RETURN_IF_ERROR(expr) \
  CALIB_RETURN_IF_ERROR_IMPL_(CALIB_STATUS_MACROS_CONCAT_(calib_status_value_, __LINE__), expr)

#define CALIB_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                                 \
  if (!tmp.ok()) return std::move(tmp).status();     \
  lhs = std::move(tmp).value()

#define ASSIGN_OR_RETURN(lhs, expr)                                                                \
  CALIB_ASSIGN_OR_RETURN_IMPL_(CALIB_STATUS_MACROS_CONCAT_(calib_status_or_value_, __LINE__), lhs, \
                               expr)

#endif  // CALIB_BASE_STATUS_MACROS_H_
