// Uploading a whole dataset directory into a session (calibctl upload, calibctl demo).
#ifndef CALIB_CLIENT_CALIBCTL_UPLOAD_H_
#define CALIB_CLIENT_CALIBCTL_UPLOAD_H_

#include <cstddef>
#include <iosfwd>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/client/client.h"
#include "calib/dataset/dataset.h"

namespace calibctl {

// What an upload did.
struct UploadSummary {
  std::size_t total = 0;                     // poses uploaded
  std::size_t accepted = 0;                  // captures the server accepted
  std::size_t point_count = 0;               // scan points sent
  double seconds = 0;                        // wall time of the whole upload
  std::vector<calib::v1::Capture> rejected;  // by pose id
};

// Uploads every pose of `dataset` into the session with `parallel` concurrent uploads
// (scans with Client::UploadCaptureFile, measured apexes with AddMeasuredCapture); a
// progress bar on stderr when `progress`. A rejected scan is counted, not an error. The
// first RPC error stops it and is returned with the pose and file named (the captures
// already stored stay).
absl::StatusOr<UploadSummary> UploadDataset(
    calib::client::Client& client, const std::string& session_id,
    const std::vector<calib::dataset::CaptureSource>& dataset, int parallel, bool progress);

// "session S: N captures uploaded in T s (P points): A accepted, R rejected" and the table
// of the rejected scans with their reasons.
void PrintUploadSummary(const std::string& session_id, const UploadSummary& summary,
                        std::ostream& out);

}  // namespace calibctl

#endif  // CALIB_CLIENT_CALIBCTL_UPLOAD_H_
