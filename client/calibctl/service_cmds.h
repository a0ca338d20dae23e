// Helpers shared by the server commands (service_cmds.cc) and demo (simulate_cmds.cc).
#ifndef CALIB_CLIENT_CALIBCTL_SERVICE_CMDS_H_
#define CALIB_CLIENT_CALIBCTL_SERVICE_CMDS_H_

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "calib/client/client.h"
#include "calib/dataset/dataset.h"
#include "commands.h"
#include "nlohmann/json.hpp"

namespace calibctl {

absl::StatusOr<calib::client::Client> ConnectClient(const Context& ctx);

nlohmann::json ProtoJson(const google::protobuf::Message& message);
nlohmann::json ResultJson(const calib::v1::CalibrationResult& result);
nlohmann::json JobJson(const calib::v1::Job& job);
void PrintJson(const nlohmann::json& j);

// The before/after table, the parameter table and the diagnostics line. With `truth_model`
// (a model file, e.g. a simulated cell's truth/true_model.yaml) the parameter table also
// shows the true values and the identified-minus-true error.
int PrintResultTables(const calib::v1::CalibrationResult& result, std::ostream& out,
                      const std::string& truth_model = "");
std::function<bool(const calib::v1::JobProgress&)> ProgressPrinter(bool quiet);
int JobExit(const calib::v1::Job& job);

struct UploadSummary {
  std::size_t total = 0;
  std::size_t accepted = 0;
  std::size_t point_count = 0;
  double seconds = 0;
  std::vector<calib::v1::Capture> rejected;
};

// Uploads every pose of `dataset` (calib::dataset::ReadCaptureSources) into the session with
// `parallel` concurrent uploads; a progress bar on stderr when `progress`. The first RPC error
// stops it (the captures already stored stay).
absl::StatusOr<UploadSummary> UploadDataset(
    calib::client::Client& client, const std::string& session_id,
    const std::vector<calib::dataset::CaptureSource>& dataset, int parallel, bool progress);
void PrintUploadSummary(const std::string& session_id, const UploadSummary& summary,
                        std::ostream& out);

}  // namespace calibctl

#endif  // CALIB_CLIENT_CALIBCTL_SERVICE_CMDS_H_
