#include "server/ingest/upload_budget.h"

#include <utility>

#include "absl/strings/str_format.h"

namespace calib::server {
namespace {

double MiB(int64_t bytes) { return static_cast<double>(bytes) / (1 << 20); }

}  // namespace

UploadBudget::Reservation::Reservation(Reservation&& other) noexcept
    : budget_(std::exchange(other.budget_, nullptr)), bytes_(std::exchange(other.bytes_, 0)) {}

UploadBudget::Reservation& UploadBudget::Reservation::operator=(Reservation&& other) noexcept {
  if (this != &other) {
    Release();
    budget_ = std::exchange(other.budget_, nullptr);
    bytes_ = std::exchange(other.bytes_, 0);
  }
  return *this;
}

UploadBudget::Reservation::~Reservation() { Release(); }

void UploadBudget::Reservation::Release() {
  if (budget_ == nullptr) return;
  std::lock_guard<std::mutex> lock(budget_->mu_);
  budget_->in_flight_ -= bytes_;
  budget_ = nullptr;
  bytes_ = 0;
}

absl::StatusOr<UploadBudget::Reservation> UploadBudget::Reserve(int64_t bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  if (bytes > budget_bytes_ - in_flight_) {
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the server is busy: this upload needs %d bytes (%.1f MiB) but uploads in flight "
        "already hold %d of its max_upload_bytes_in_flight budget of %d bytes (%.0f MiB); "
        "nothing was read or stored: retry later",
        bytes, MiB(bytes), in_flight_, budget_bytes_, MiB(budget_bytes_)));
  }
  in_flight_ += bytes;
  return Reservation(this, bytes);
}

int64_t UploadBudget::in_flight_bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return in_flight_;
}

}  // namespace calib::server
