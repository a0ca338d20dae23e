// calibctl upload DIR: a whole dataset directory (poses.csv + scans, or points.csv) into a
// new or existing session, with parallel uploads and a summary of the rejected scans.
#include <algorithm>
#include <atomic>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "feature_proto.h"
#include "nlohmann/json.hpp"
#include "service_common.h"
#include "upload.h"

namespace calibctl {

absl::StatusOr<UploadSummary> UploadDataset(
    Client& client, const std::string& session_id,
    const std::vector<calib::dataset::CaptureSource>& dataset, int parallel, bool progress) {
  UploadSummary summary;
  summary.total = dataset.size();
  ProgressBar bar(dataset.size(), progress);
  std::mutex mu;
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  absl::Status first_error = absl::OkStatus();
  auto worker = [&] {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= dataset.size()) return;
      {
        std::lock_guard<std::mutex> lock(mu);
        if (!first_error.ok()) return;
      }
      const calib::dataset::CaptureSource& pose = dataset[i];
      std::vector<v1::MarkerPoint> markers;
      for (const calib::dataset::MarkerPoint& m : pose.markers) {
        v1::MarkerPoint& mp = markers.emplace_back();
        mp.set_marker(m.marker);
        *mp.mutable_position_mm() = ToVec3(m.position_mm);
      }
      absl::StatusOr<v1::Capture> capture =
          pose.apex_mm.has_value()
              ? client.AddMeasuredCapture(session_id, pose.pose_id, pose.joints_deg,
                                          pose.apex_mm->x(), pose.apex_mm->y(), pose.apex_mm->z(),
                                          markers)
              : client.UploadCaptureFile(session_id, pose.pose_id, pose.joints_deg, pose.scan_path);
      std::lock_guard<std::mutex> lock(mu);
      ++done;
      if (!capture.ok()) {
        if (first_error.ok()) {
          first_error = absl::Status(capture.status().code(),
                                     absl::StrCat("pose ", pose.pose_id, " (",
                                                  pose.apex_mm ? "points.csv" : pose.scan_path,
                                                  "): ", capture.status().message()));
        }
        return;
      }
      summary.point_count += static_cast<std::size_t>(capture->point_count());
      if (capture->state() == v1::CAPTURE_STATE_ACCEPTED) {
        ++summary.accepted;
      } else {
        summary.rejected.push_back(*capture);
      }
      bar.Update(done, absl::StrCat("pose ", pose.pose_id, " ",
                                    calib::client::CaptureStateName(capture->state())));
    }
  };
  const auto t0 = absl::Now();
  std::vector<std::thread> threads;
  for (int t = 0; t < std::max(1, parallel); ++t) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  bar.Finish();
  summary.seconds = absl::ToDoubleSeconds(absl::Now() - t0);
  if (!first_error.ok()) return first_error;
  std::sort(summary.rejected.begin(), summary.rejected.end(),
            [](const auto& a, const auto& b) { return a.pose_id() < b.pose_id(); });
  return summary;
}

void PrintUploadSummary(const std::string& session_id, const UploadSummary& s, std::ostream& out) {
  out << absl::StrFormat(
      "session %s: %d captures uploaded in %.1f s (%d points): %d accepted, %d rejected\n",
      session_id, s.total, s.seconds, s.point_count, s.accepted, s.rejected.size());
  if (!s.rejected.empty()) {
    out << "rejected scans:\n";
    Table t({"pose", "points", "reason"});
    for (const auto& c : s.rejected) {
      t.AddRow(
          {std::to_string(c.pose_id()), std::to_string(c.point_count()), c.rejection_reason()});
    }
    t.Print(out);
  }
}

namespace {

struct UploadOptions {
  std::string file;  // the dataset directory
  std::string session;
  std::string robot = "rb5-850";
  std::string name;
  double leg_length_mm = 0;
  int parallel = 2;
  bool use_points = false;
  bool json = false;
};

}  // namespace

void AddUploadCommand(CLI::App& app, Context& ctx) {
  const auto up = AddSubcommand(
      app, "upload", "upload a whole dataset directory (poses.csv + scans, or points.csv)", "DIR",
      &UploadOptions::file, "dataset directory");
  up.cmd->add_option("-s,--session", up.args->session, "session id (default: create one)");
  up.cmd->add_option("--robot", up.args->robot, "robot model of a new session")
      ->capture_default_str();
  up.cmd->add_option("--name", up.args->name, "display name of a new session");
  up.cmd->add_option("--leg-length-mm", up.args->leg_length_mm, "jig edge length of a new session");
  up.cmd->add_option("-j,--parallel", up.args->parallel, "concurrent uploads")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  up.cmd->add_flag("--use-points", up.args->use_points,
                   "send points.csv's measured apexes even where a scan exists");
  up.cmd->add_flag("--json", up.args->json, "print the summary as JSON");
  BindConnected(up.cmd, ctx, [a = up.args, &ctx](Client& c) {
    absl::StatusOr<std::vector<calib::dataset::CaptureSource>> dataset =
        calib::dataset::ReadCaptureSources(a->file, a->use_points);
    if (!dataset.ok()) return Fail(dataset.status());
    std::string session_id = a->session;
    if (session_id.empty()) {
      absl::StatusOr<v1::Session> s =
          c.CreateSession(a->robot, a->name.empty() ? a->file : a->name,
                          a->leg_length_mm > 0 ? a->leg_length_mm : 0.0);
      if (!s.ok()) return Fail(s.status());
      session_id = s->session_id();
      if (!ctx.quiet) std::cerr << "created session " << session_id << "\n";
    }
    absl::StatusOr<UploadSummary> summary =
        UploadDataset(c, session_id, *dataset, a->parallel, !ctx.quiet);
    if (!summary.ok()) return Fail(summary.status());
    if (a->json) {
      nlohmann::json j;
      j["session_id"] = session_id;
      j["uploaded"] = summary->total;
      j["accepted"] = summary->accepted;
      j["seconds"] = summary->seconds;
      j["rejected"] = nlohmann::json::array();
      for (const auto& r : summary->rejected) {
        j["rejected"].push_back({{"pose_id", r.pose_id()}, {"reason", r.rejection_reason()}});
      }
      PrintJson(j);
    } else {
      PrintUploadSummary(session_id, *summary, std::cerr);
      std::cout << session_id << "\n";
    }
    return kExitOk;
  });
}

}  // namespace calibctl
