#include "served_report.h"

#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>

#include "absl/strings/str_cat.h"
#include "calib/base/grpc_status.h"
#include "calib/base/status_macros.h"
#include "calib/v1/capture.grpc.pb.h"
#include "calib/v1/job.grpc.pb.h"
#include "calib/v1/session.grpc.pb.h"
#include "fixture.h"
#include "server/server.h"

namespace calib::report::testing {
namespace {

namespace v1 = ::calib::v1;

// `status` with `what` in front of its message.
absl::Status Step(const grpc::Status& status, const std::string& what) {
  const absl::Status s = base::FromGrpcStatus(status);
  return s.ok() ? s : absl::Status(s.code(), absl::StrCat(what, ": ", s.message()));
}

// Uploads `cloud` as pose `pose` (one header, one chunk).
absl::StatusOr<v1::Capture> Upload(v1::CaptureService::Stub& stub, const std::string& session,
                                   int pose, const std::vector<double>& joints_deg,
                                   const cloud::PointCloud& cloud) {
  grpc::ClientContext ctx;
  v1::UploadCaptureResponse resp;
  auto writer = stub.UploadCapture(&ctx, &resp);
  v1::UploadCaptureRequest header;
  v1::UploadCaptureHeader* h = header.mutable_header();
  h->set_session_id(session);
  h->set_pose_id(pose);
  h->mutable_joints_deg()->Add(joints_deg.begin(), joints_deg.end());
  h->set_point_format(v1::POINT_FORMAT_XYZ_F32_LE);
  h->set_point_count(static_cast<int64_t>(cloud.size()));
  writer->Write(header);
  v1::UploadCaptureRequest chunk;
  chunk.set_chunk(reinterpret_cast<const char*>(cloud.points.data()), cloud.size() * 12);
  writer->Write(chunk);
  writer->WritesDone();
  RETURN_IF_ERROR(Step(writer->Finish(), absl::StrCat("upload of pose ", pose)));
  return resp.capture();
}

}  // namespace

absl::StatusOr<ServedReport> ReportThroughCalibd(const std::string& data_dir) {
  spdlog::set_level(spdlog::level::off);
  ASSIGN_OR_RETURN(const sim::VirtualCell cell, sim::SimulateCell(RenderedCellOptions()));
  server::ServerConfig config;
  config.port = 0;
  config.bind = "127.0.0.1";
  config.data_dir = data_dir;
  config.workers = 1;
  config.drain_seconds = 0;
  ASSIGN_OR_RETURN(std::unique_ptr<server::CalibServer> calibd,
                   server::CalibServer::Start(config, {}));
  auto channel = grpc::CreateChannel(calibd->address(), grpc::InsecureChannelCredentials());
  auto sessions = v1::SessionService::NewStub(channel);
  auto captures = v1::CaptureService::NewStub(channel);
  auto jobs = v1::CalibrationService::NewStub(channel);

  v1::CreateSessionRequest create;
  create.set_robot_model(cell.nominal.name);
  create.set_display_name("virtual RB5-850 cell (through calibd)");
  v1::Session session;
  {
    grpc::ClientContext ctx;
    RETURN_IF_ERROR(Step(sessions->CreateSession(&ctx, create, &session), "CreateSession"));
  }
  ServedReport out;
  for (size_t k = 0; k < cell.poses.size(); ++k) {
    const sim::CellPose& p = cell.poses[k];
    ASSIGN_OR_RETURN(const v1::Capture c, Upload(*captures, session.session_id(),
                                                 static_cast<int>(k), p.joints_deg, p.scan->cloud));
    out.accepted_scans += c.state() == v1::CAPTURE_STATE_ACCEPTED;
  }
  ASSIGN_OR_RETURN(const v1::Capture plate,
                   Upload(*captures, session.session_id(), static_cast<int>(cell.poses.size()),
                          cell.poses.front().joints_deg, FlatPlate()));
  if (plate.state() != v1::CAPTURE_STATE_REJECTED) {
    return absl::InternalError("the flat plate's scan was not rejected");
  }

  v1::SubmitCalibrationRequest submit;
  submit.set_session_id(session.session_id());
  submit.set_display_name("served");
  submit.mutable_options()->set_k_folds(4);
  submit.mutable_split()->set_test_fraction(13.0 / 63.0);
  v1::Job job;
  {
    grpc::ClientContext ctx;
    RETURN_IF_ERROR(Step(jobs->SubmitCalibration(&ctx, submit, &job), "SubmitCalibration"));
  }
  {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(120));
    v1::WatchJobRequest watch;
    watch.set_job_id(job.job_id());
    auto reader = jobs->WatchJob(&ctx, watch);
    v1::WatchJobResponse msg;
    while (reader->Read(&msg)) {
      if (msg.done()) out.job = msg.job();
    }
    RETURN_IF_ERROR(Step(reader->Finish(), "WatchJob"));
  }
  if (out.job.state() != v1::JOB_STATE_SUCCEEDED) {
    return absl::InternalError(
        absl::StrCat("job ", job.job_id(), " did not succeed: ", out.job.error().message()));
  }
  v1::GetJobReportRequest get;
  get.set_job_id(job.job_id());
  grpc::ClientContext ctx;
  RETURN_IF_ERROR(Step(jobs->GetJobReport(&ctx, get, &out.report), "GetJobReport"));
  calibd->Shutdown(0);
  return out;
}

}  // namespace calib::report::testing
