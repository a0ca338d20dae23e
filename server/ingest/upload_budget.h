// UploadBudget: the server-wide budget of upload bytes in flight
// (ServerConfig::max_upload_bytes_in_flight). An upload reserves the bytes its header
// declares (12 x point_count) before any chunk is read, and holds them until it is over:
// the Reservation gives them back when it is destroyed, on every path (stored, refused,
// failed, cancelled, timed out). A reservation that would exceed the budget is refused at
// once with ResourceExhausted, so memory stays bounded however many cells upload at once.
#ifndef CALIB_SERVER_INGEST_UPLOAD_BUDGET_H_
#define CALIB_SERVER_INGEST_UPLOAD_BUDGET_H_

#include <cstdint>
#include <mutex>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"

namespace calib::server {

class UploadBudget {
 public:
  // Bytes held by one upload; released by the destructor (movable, not copyable).
  class Reservation {
   public:
    Reservation() = default;
    Reservation(Reservation&& other) noexcept;
    Reservation& operator=(Reservation&& other) noexcept;
    Reservation(const Reservation&) = delete;
    Reservation& operator=(const Reservation&) = delete;
    ~Reservation();

    int64_t bytes() const { return bytes_; }

   private:
    friend class UploadBudget;
    Reservation(UploadBudget* budget, int64_t bytes) : budget_(budget), bytes_(bytes) {}
    void Release();

    UploadBudget* budget_ = nullptr;
    int64_t bytes_ = 0;
  };

  explicit UploadBudget(int64_t budget_bytes) : budget_bytes_(budget_bytes) {}

  // Reserves `bytes` (>= 0). ResourceExhausted when the uploads in flight plus `bytes`
  // would exceed the budget; the message gives the figures and says to retry later.
  absl::StatusOr<Reservation> Reserve(int64_t bytes);

  int64_t budget_bytes() const { return budget_bytes_; }
  int64_t in_flight_bytes() const;

 private:
  const int64_t budget_bytes_;
  mutable std::mutex mu_;  // std, not absl: seen by TSan (calib/base/sync.h)
  int64_t in_flight_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace calib::server

#endif  // CALIB_SERVER_INGEST_UPLOAD_BUDGET_H_
