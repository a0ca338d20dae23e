#include "server/services.h"

#include <spdlog/spdlog.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "calib/cloud/scan_io.h"
#include "calib/feature/apex.h"
#include "server/convert.h"
#include "server/status_convert.h"

namespace calib::server {
namespace {

static_assert(std::endian::native == std::endian::little,
              "POINT_FORMAT_XYZ_F32_LE is read in place: a little-endian host is required");

grpc::Status Invalid(const std::string& msg) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, msg);
}

// page_size: 0 -> `def`, clamped to 1000; negative is an error.
absl::StatusOr<int> PageSize(int requested, int def) {
  if (requested < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("page_size %d is negative (0 = the default %d)", requested, def));
  }
  if (requested == 0) return def;
  return std::min(requested, 1000);
}

absl::Status CheckJoints(const google::protobuf::RepeatedField<double>& joints,
                         const storage::SessionRecord& session) {
  if (joints.size() != session.joint_count) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "joints_deg has %d values, but robot model '%s' of session '%s' has %d joints",
        joints.size(), session.robot_model, session.session_id, session.joint_count));
  }
  for (int i = 0; i < joints.size(); ++i) {
    if (!std::isfinite(joints[i])) {
      return absl::InvalidArgumentError(
          absl::StrFormat("joints_deg[%d] is not finite (%g)", i, joints[i]));
    }
    if (std::abs(joints[i]) > 720) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "joints_deg[%d] = %g deg is not a joint angle in degrees (|q| > 720): send degrees, "
          "not radians or encoder counts",
          i, joints[i]));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<storage::SessionRecord> LoadSession(storage::Store* store,
                                                   const std::string& session_id) {
  if (session_id.empty()) {
    return absl::InvalidArgumentError("session_id is empty (CreateSession returns one)");
  }
  return store->GetSession(session_id);
}

// The existing capture at a pose blocks a new one unless it was rejected.
absl::Status CheckPoseFree(storage::Store* store, const std::string& session_id, int pose_id) {
  if (pose_id < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("pose_id %d is negative: pose ids are >= 0", pose_id));
  }
  absl::StatusOr<storage::CaptureRecord> existing = store->GetCapture(session_id, pose_id);
  if (existing.ok() && existing->state != storage::CaptureState::kRejected) {
    return absl::AlreadyExistsError(
        absl::StrFormat("session '%s' already has an accepted capture at pose_id %d: delete it "
                        "(DeleteCapture) to replace it, or use another pose_id",
                        session_id, pose_id));
  }
  return absl::OkStatus();
}

// Runs the feature estimator on `cloud` and writes the outcome into `rec` (state,
// rejection_reason, apex_mm, feature_data). A scan without a usable jig (NotFound /
// FailedPrecondition from the estimator) is a REJECTED outcome, not an error; errors are
// InvalidArgument (bad cloud) and Internal.
absl::Status EstimateInto(const cloud::PointCloud& cloud, const storage::SessionRecord& session,
                          const ServerConfig& config, storage::CaptureRecord* rec) {
  feature::ApexOptions fopt;
  fopt.jig.leg_length_mm = session.jig_leg_length_mm;
  fopt.seed = config.feature_seed;
  absl::StatusOr<feature::ApexStrategy> strategy =
      feature::ParseApexStrategy(config.feature_strategy);
  if (strategy.ok()) fopt.strategy = *strategy;
  const absl::Time t0 = absl::Now();
  absl::StatusOr<feature::ApexResult> apex = feature::EstimateApex(cloud, fopt);
  const double estimate_ms = absl::ToDoubleMilliseconds(absl::Now() - t0);
  rec->feature_data.clear();
  rec->rejection_reason.clear();
  if (apex.ok()) {
    calib::v1::FeatureResult fr;
    FeatureToProto(*apex, estimate_ms, &fr);
    rec->state = storage::CaptureState::kAccepted;
    rec->apex_mm[0] = apex->apex_mm.x();
    rec->apex_mm[1] = apex->apex_mm.y();
    rec->apex_mm[2] = apex->apex_mm.z();
    fr.SerializeToString(&rec->feature_data);
    return absl::OkStatus();
  }
  if (absl::IsNotFound(apex.status()) || absl::IsFailedPrecondition(apex.status())) {
    // The scan is fine as data but shows no usable jig: stored as rejected, with its scan.
    rec->state = storage::CaptureState::kRejected;
    rec->rejection_reason = std::string(apex.status().message());
    rec->apex_mm[0] = rec->apex_mm[1] = rec->apex_mm[2] = 0;
    return absl::OkStatus();
  }
  return apex.status();
}

}  // namespace

// --- RobotService ----------------------------------------------------------------------

grpc::Status RobotServiceImpl::ListRobotModels(grpc::ServerContext*,
                                               const calib::v1::ListRobotModelsRequest*,
                                               calib::v1::ListRobotModelsResponse* resp) {
  absl::StatusOr<std::vector<RegisteredModel>> all = ctx_->robots->List();
  if (!all.ok()) return ToGrpcStatus(all.status());
  for (const RegisteredModel& m : *all) {
    ModelToProto(m.model, m.builtin, m.description, resp->add_robot_models());
  }
  return grpc::Status::OK;
}

grpc::Status RobotServiceImpl::GetRobotModel(grpc::ServerContext*,
                                             const calib::v1::GetRobotModelRequest* req,
                                             calib::v1::RobotModel* resp) {
  if (req->name().empty()) return Invalid("name is empty (ListRobotModels lists the names)");
  absl::StatusOr<RegisteredModel> m = ctx_->robots->Get(req->name());
  if (!m.ok()) return ToGrpcStatus(m.status());
  ModelToProto(m->model, m->builtin, m->description, resp);
  return grpc::Status::OK;
}

grpc::Status RobotServiceImpl::CreateRobotModel(grpc::ServerContext*,
                                                const calib::v1::CreateRobotModelRequest* req,
                                                calib::v1::RobotModel* resp) {
  absl::StatusOr<RegisteredModel> m = ctx_->robots->Create(req->name(), req->model_text());
  if (!m.ok()) return ToGrpcStatus(m.status());
  ModelToProto(m->model, m->builtin, m->description, resp);
  return grpc::Status::OK;
}

// --- SessionService --------------------------------------------------------------------

grpc::Status SessionServiceImpl::CreateSession(grpc::ServerContext*,
                                               const calib::v1::CreateSessionRequest* req,
                                               calib::v1::Session* resp) {
  if (req->robot_model().empty()) {
    return Invalid("robot_model is empty: name a robot model (ListRobotModels), e.g. rb5-850");
  }
  absl::StatusOr<RegisteredModel> model = ctx_->robots->Get(req->robot_model());
  if (!model.ok()) return ToGrpcStatus(model.status());
  feature::CubeCornerJig jig;
  jig.leg_length_mm = req->jig().leg_length_mm() != 0 ? req->jig().leg_length_mm()
                                                      : ctx_->config.default_jig_leg_length_mm;
  if (absl::Status s = jig.Validate(); !s.ok()) return ToGrpcStatus(s);
  storage::SessionRecord rec;
  rec.display_name = req->display_name();
  rec.robot_model = req->robot_model();
  rec.joint_count = model->model.num_joints();
  rec.jig_leg_length_mm = jig.leg_length_mm;
  absl::StatusOr<storage::SessionRecord> created =
      ctx_->store->CreateSession(rec, ctx_->config.max_sessions);
  if (!created.ok()) return ToGrpcStatus(created.status());
  SessionToProto(*created, resp);
  return grpc::Status::OK;
}

grpc::Status SessionServiceImpl::GetSession(grpc::ServerContext*,
                                            const calib::v1::GetSessionRequest* req,
                                            calib::v1::Session* resp) {
  absl::StatusOr<storage::SessionRecord> s = LoadSession(ctx_->store, req->session_id());
  if (!s.ok()) return ToGrpcStatus(s.status());
  SessionToProto(*s, resp);
  return grpc::Status::OK;
}

grpc::Status SessionServiceImpl::ListSessions(grpc::ServerContext*,
                                              const calib::v1::ListSessionsRequest* req,
                                              calib::v1::ListSessionsResponse* resp) {
  absl::StatusOr<int> size = PageSize(req->page_size(), 50);
  if (!size.ok()) return ToGrpcStatus(size.status());
  absl::StatusOr<storage::Page<storage::SessionRecord>> page =
      ctx_->store->ListSessions(*size, req->page_token());
  if (!page.ok()) return ToGrpcStatus(page.status());
  for (const storage::SessionRecord& s : page->items) SessionToProto(s, resp->add_sessions());
  resp->set_next_page_token(page->next_page_token);
  return grpc::Status::OK;
}

grpc::Status SessionServiceImpl::DeleteSession(grpc::ServerContext*,
                                               const calib::v1::DeleteSessionRequest* req,
                                               calib::v1::DeleteSessionResponse*) {
  if (req->session_id().empty()) return Invalid("session_id is empty");
  return ToGrpcStatus(ctx_->store->DeleteSession(req->session_id()));
}

// --- CaptureService --------------------------------------------------------------------

grpc::Status CaptureServiceImpl::UploadCapture(
    grpc::ServerContext* context, grpc::ServerReader<calib::v1::UploadCaptureRequest>* reader,
    calib::v1::UploadCaptureResponse* resp) {
  calib::v1::UploadCaptureRequest msg;
  if (!reader->Read(&msg)) {
    return Invalid("the upload stream is empty: send the header first, then the chunks");
  }
  if (!msg.has_header()) {
    return Invalid(
        "the first message must be the header (session_id, pose_id, joints_deg, "
        "point_format, point_count), got a chunk");
  }
  const calib::v1::UploadCaptureHeader header = msg.header();
  absl::StatusOr<storage::SessionRecord> session = LoadSession(ctx_->store, header.session_id());
  if (!session.ok()) return ToGrpcStatus(session.status());
  if (absl::Status s = CheckJoints(header.joints_deg(), *session); !s.ok()) {
    return ToGrpcStatus(s);
  }
  if (header.point_format() != calib::v1::POINT_FORMAT_XYZ_F32_LE) {
    return Invalid(absl::StrFormat(
        "point_format %d is not supported: use POINT_FORMAT_XYZ_F32_LE (packed little-endian "
        "float32 x, y, z in mm)",
        static_cast<int>(header.point_format())));
  }
  if (header.point_count() <= 0) {
    return Invalid(absl::StrFormat(
        "point_count is %d: the scan is empty (a scan of the jig has thousands of points)",
        header.point_count()));
  }
  if (header.point_count() > ctx_->config.max_scan_points) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        absl::StrFormat("point_count %d exceeds the server's max_scan_points "
                                        "%d: crop or subsample the scan around the jig",
                                        header.point_count(), ctx_->config.max_scan_points));
  }
  if (absl::Status s = CheckPoseFree(ctx_->store, header.session_id(), header.pose_id()); !s.ok()) {
    return ToGrpcStatus(s);
  }

  const absl::Time t_start = absl::Now();
  const int64_t expected_bytes = header.point_count() * 12;
  // The buffer grows with the data received (geometrically), so a header announcing a
  // large scan costs no memory until the points actually arrive.
  std::vector<float> xyz;
  xyz.reserve(static_cast<size_t>(std::min<int64_t>(expected_bytes, 4 << 20) / 4));
  int64_t received = 0;
  int64_t chunks = 0;
  while (reader->Read(&msg)) {
    if (msg.has_header()) {
      return Invalid(absl::StrFormat(
          "message %d is a second header: an upload carries one header, then chunks", chunks + 1));
    }
    const std::string& chunk = msg.chunk();
    ++chunks;
    if (static_cast<int64_t>(chunk.size()) > ctx_->config.max_chunk_bytes) {
      return grpc::Status(
          grpc::StatusCode::RESOURCE_EXHAUSTED,
          absl::StrFormat("chunk %d has %d bytes, above the server's limit of %d bytes: send "
                          "smaller chunks (nothing was stored)",
                          chunks, chunk.size(), ctx_->config.max_chunk_bytes));
    }
    if (received + static_cast<int64_t>(chunk.size()) > expected_bytes) {
      return Invalid(absl::StrFormat(
          "point count mismatch: the header announced %d points (%d bytes) but the stream "
          "carries more than that (at least %d bytes); nothing was stored",
          header.point_count(), expected_bytes, received + static_cast<int64_t>(chunk.size())));
    }
    const size_t need_floats = static_cast<size_t>(received + chunk.size() + 3) / 4;
    if (need_floats > xyz.size()) xyz.resize(need_floats);
    std::memcpy(reinterpret_cast<char*>(xyz.data()) + received, chunk.data(), chunk.size());
    received += static_cast<int64_t>(chunk.size());
  }
  if (context->IsCancelled()) {
    return grpc::Status(grpc::StatusCode::CANCELLED,
                        "the upload was cancelled by the client; nothing was stored");
  }
  if (received != expected_bytes) {
    return Invalid(absl::StrFormat(
        "point count mismatch: the header announced %d points (%d bytes) but the stream "
        "carried %d bytes (%.2f points); nothing was stored",
        header.point_count(), expected_bytes, received, static_cast<double>(received) / 12.0));
  }
  const absl::Time t_received = absl::Now();
  int64_t non_finite = 0;
  int64_t first_bad = -1;
  for (int64_t i = 0; i < header.point_count(); ++i) {
    const float* p = xyz.data() + 3 * i;
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      if (first_bad < 0) first_bad = i;
      ++non_finite;
    }
  }
  if (non_finite > 0) {
    return Invalid(absl::StrFormat(
        "the scan has %d non-finite (NaN/Inf) points, the first is point %d: drop invalid "
        "points before uploading; nothing was stored",
        non_finite, first_bad));
  }
  cloud::ValidationOptions vopt;
  vopt.max_points = static_cast<size_t>(ctx_->config.max_scan_points);
  absl::StatusOr<cloud::PointCloud> cloud =
      cloud::CloudFromPackedXyz(xyz.data(), static_cast<size_t>(header.point_count()), vopt);
  if (!cloud.ok()) {
    return Invalid(absl::StrCat(cloud.status().message(), "; nothing was stored"));
  }

  storage::CaptureRecord rec;
  rec.session_id = header.session_id();
  rec.pose_id = header.pose_id();
  rec.joints_deg.assign(header.joints_deg().begin(), header.joints_deg().end());
  rec.source = storage::CaptureSource::kScan;
  rec.point_count = header.point_count();
  const absl::Time t0 = absl::Now();
  if (absl::Status s = EstimateInto(*cloud, *session, ctx_->config, &rec); !s.ok()) {
    return absl::IsInvalidArgument(s) ? Invalid(absl::StrCat(s.message(), "; nothing was stored"))
                                      : ToGrpcStatus(s);
  }
  const double estimate_ms = absl::ToDoubleMilliseconds(absl::Now() - t0);
  const absl::string_view raw(reinterpret_cast<const char*>(xyz.data()),
                              static_cast<size_t>(expected_bytes));
  const absl::Time t_store = absl::Now();
  absl::StatusOr<storage::CaptureRecord> stored = ctx_->store->CreateCapture(rec, raw);
  if (!stored.ok()) return ToGrpcStatus(stored.status());
  spdlog::debug(
      "upload {}/{}: {} points, receive {:.1f} ms, validate {:.1f} ms, estimate {:.1f} ms, "
      "store {:.1f} ms, {}",
      rec.session_id, rec.pose_id, rec.point_count,
      absl::ToDoubleMilliseconds(t_received - t_start), absl::ToDoubleMilliseconds(t0 - t_received),
      estimate_ms, absl::ToDoubleMilliseconds(absl::Now() - t_store),
      rec.state == storage::CaptureState::kAccepted ? "accepted" : "rejected");
  CaptureToProto(*stored, resp->mutable_capture());
  return grpc::Status::OK;
}

grpc::Status CaptureServiceImpl::AddMeasuredCapture(grpc::ServerContext*,
                                                    const calib::v1::AddMeasuredCaptureRequest* req,
                                                    calib::v1::Capture* resp) {
  absl::StatusOr<storage::SessionRecord> session = LoadSession(ctx_->store, req->session_id());
  if (!session.ok()) return ToGrpcStatus(session.status());
  if (absl::Status s = CheckJoints(req->joints_deg(), *session); !s.ok()) return ToGrpcStatus(s);
  if (!req->has_apex_mm()) return Invalid("apex_mm is missing");
  const double a[3] = {req->apex_mm().x(), req->apex_mm().y(), req->apex_mm().z()};
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(a[i]) || std::abs(a[i]) > 100'000) {
      return Invalid(
          absl::StrFormat("apex_mm component %d = %g is not a finite coordinate "
                          "within 100 m (mm expected)",
                          i, a[i]));
    }
  }
  if (absl::Status s = CheckPoseFree(ctx_->store, req->session_id(), req->pose_id()); !s.ok()) {
    return ToGrpcStatus(s);
  }
  storage::CaptureRecord rec;
  rec.session_id = req->session_id();
  rec.pose_id = req->pose_id();
  rec.joints_deg.assign(req->joints_deg().begin(), req->joints_deg().end());
  rec.source = storage::CaptureSource::kMeasured;
  rec.state = storage::CaptureState::kAccepted;
  for (int i = 0; i < 3; ++i) rec.apex_mm[i] = a[i];
  absl::StatusOr<storage::CaptureRecord> stored = ctx_->store->CreateCapture(rec);
  if (!stored.ok()) return ToGrpcStatus(stored.status());
  CaptureToProto(*stored, resp);
  return grpc::Status::OK;
}

grpc::Status CaptureServiceImpl::GetCapture(grpc::ServerContext*,
                                            const calib::v1::GetCaptureRequest* req,
                                            calib::v1::Capture* resp) {
  if (req->session_id().empty()) return Invalid("session_id is empty");
  absl::StatusOr<storage::CaptureRecord> c =
      ctx_->store->GetCapture(req->session_id(), req->pose_id());
  if (!c.ok()) return ToGrpcStatus(c.status());
  CaptureToProto(*c, resp);
  return grpc::Status::OK;
}

grpc::Status CaptureServiceImpl::ListCaptures(grpc::ServerContext*,
                                              const calib::v1::ListCapturesRequest* req,
                                              calib::v1::ListCapturesResponse* resp) {
  if (req->session_id().empty()) return Invalid("session_id is empty");
  absl::StatusOr<int> size = PageSize(req->page_size(), 100);
  if (!size.ok()) return ToGrpcStatus(size.status());
  absl::StatusOr<storage::Page<storage::CaptureRecord>> page =
      ctx_->store->ListCaptures(req->session_id(), *size, req->page_token());
  if (!page.ok()) return ToGrpcStatus(page.status());
  for (const storage::CaptureRecord& c : page->items) CaptureToProto(c, resp->add_captures());
  resp->set_next_page_token(page->next_page_token);
  return grpc::Status::OK;
}

grpc::Status CaptureServiceImpl::ReprocessCapture(grpc::ServerContext*,
                                                  const calib::v1::ReprocessCaptureRequest* req,
                                                  calib::v1::Capture* resp) {
  absl::StatusOr<storage::SessionRecord> session = LoadSession(ctx_->store, req->session_id());
  if (!session.ok()) return ToGrpcStatus(session.status());
  absl::StatusOr<storage::CaptureRecord> rec =
      ctx_->store->GetCapture(req->session_id(), req->pose_id());
  if (!rec.ok()) return ToGrpcStatus(rec.status());
  if (rec->source != storage::CaptureSource::kScan) {
    return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                        absl::StrFormat("capture %d of session '%s' was added from a measured "
                                        "apex: it has no scan to re-process",
                                        req->pose_id(), req->session_id()));
  }
  absl::StatusOr<std::string> raw = ctx_->store->GetCaptureScan(req->session_id(), req->pose_id());
  if (!raw.ok()) return ToGrpcStatus(raw.status());
  const size_t n = raw->size() / 12;
  std::vector<float> xyz(3 * n);
  std::memcpy(xyz.data(), raw->data(), 12 * n);
  cloud::ValidationOptions vopt;
  vopt.max_points = std::max<size_t>(n, 1);
  absl::StatusOr<cloud::PointCloud> cloud = cloud::CloudFromPackedXyz(xyz.data(), n, vopt);
  if (!cloud.ok()) return ToGrpcStatus(cloud.status());
  if (absl::Status s = EstimateInto(*cloud, *session, ctx_->config, &*rec); !s.ok()) {
    return ToGrpcStatus(s);
  }
  absl::StatusOr<storage::CaptureRecord> updated = ctx_->store->UpdateCaptureFeature(*rec);
  if (!updated.ok()) return ToGrpcStatus(updated.status());
  CaptureToProto(*updated, resp);
  return grpc::Status::OK;
}

grpc::Status CaptureServiceImpl::DeleteCapture(grpc::ServerContext*,
                                               const calib::v1::DeleteCaptureRequest* req,
                                               calib::v1::DeleteCaptureResponse*) {
  if (req->session_id().empty()) return Invalid("session_id is empty");
  return ToGrpcStatus(ctx_->store->DeleteCapture(req->session_id(), req->pose_id()));
}

// --- CalibrationService ----------------------------------------------------------------

namespace {

absl::Status FillJob(storage::Store* store, const storage::JobRecord& rec, bool with_result,
                     calib::v1::Job* out) {
  calib::v1::CalibrationResult result;
  bool have = false;
  if (with_result && rec.state == storage::JobState::kSucceeded) {
    absl::StatusOr<storage::ResultRecord> r = store->GetResult(rec.job_id);
    if (!r.ok()) return r.status();
    if (!result.ParseFromString(r->result_data)) {
      return absl::DataLossError(
          absl::StrCat("stored result of job '", rec.job_id, "' is corrupt"));
    }
    have = true;
  }
  JobToProto(rec, have ? &result : nullptr, out);
  return absl::OkStatus();
}

}  // namespace

grpc::Status CalibrationServiceImpl::SubmitCalibration(
    grpc::ServerContext*, const calib::v1::SubmitCalibrationRequest* req, calib::v1::Job* resp) {
  absl::StatusOr<storage::SessionRecord> session = LoadSession(ctx_->store, req->session_id());
  if (!session.ok()) return ToGrpcStatus(session.status());
  absl::StatusOr<calibration::CalibrationOptions> options = OptionsFromProto(*req);
  if (!options.ok()) return ToGrpcStatus(options.status());
  if (!std::isfinite(req->deadline_seconds()) || req->deadline_seconds() < 0) {
    return Invalid(absl::StrFormat("deadline_seconds %g must be >= 0 (0 = server default %g s)",
                                   req->deadline_seconds(), ctx_->config.job_timeout_seconds));
  }
  if (ctx_->runner->shutting_down()) {
    return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                        "the server is shutting down: submit again after it restarts");
  }
  if (session->accepted_capture_count < kMinCapturesForCalibration) {
    return grpc::Status(
        grpc::StatusCode::FAILED_PRECONDITION,
        absl::StrFormat("session '%s' has %d accepted captures (%d rejected); calibration "
                        "needs at least %d (the paper uses 64): upload more poses",
                        session->session_id, session->accepted_capture_count,
                        session->capture_count - session->accepted_capture_count,
                        kMinCapturesForCalibration));
  }
  storage::JobRecord rec;
  rec.session_id = req->session_id();
  rec.display_name = req->display_name();
  rec.capture_count = session->accepted_capture_count;
  rec.max_iterations = options->max_iterations;
  rec.stage = "queued";
  req->SerializeToString(&rec.request_data);
  absl::StatusOr<storage::JobRecord> job = ctx_->store->CreateJob(rec);
  if (!job.ok()) return ToGrpcStatus(job.status());
  ctx_->runner->Enqueue(job->job_id);
  JobToProto(*job, nullptr, resp);
  return grpc::Status::OK;
}

grpc::Status CalibrationServiceImpl::GetJob(grpc::ServerContext*,
                                            const calib::v1::GetJobRequest* req,
                                            calib::v1::Job* resp) {
  if (req->job_id().empty()) return Invalid("job_id is empty");
  absl::StatusOr<storage::JobRecord> job = ctx_->store->GetJob(req->job_id());
  if (!job.ok()) return ToGrpcStatus(job.status());
  return ToGrpcStatus(FillJob(ctx_->store, *job, true, resp));
}

grpc::Status CalibrationServiceImpl::ListJobs(grpc::ServerContext*,
                                              const calib::v1::ListJobsRequest* req,
                                              calib::v1::ListJobsResponse* resp) {
  absl::StatusOr<int> size = PageSize(req->page_size(), 50);
  if (!size.ok()) return ToGrpcStatus(size.status());
  absl::StatusOr<storage::Page<storage::JobRecord>> page =
      ctx_->store->ListJobs(req->session_id(), *size, req->page_token());
  if (!page.ok()) return ToGrpcStatus(page.status());
  for (const storage::JobRecord& j : page->items) JobToProto(j, nullptr, resp->add_jobs());
  resp->set_next_page_token(page->next_page_token);
  return grpc::Status::OK;
}

grpc::Status CalibrationServiceImpl::CancelJob(grpc::ServerContext*,
                                               const calib::v1::CancelJobRequest* req,
                                               calib::v1::Job* resp) {
  if (req->job_id().empty()) return Invalid("job_id is empty");
  absl::StatusOr<storage::JobRecord> job = ctx_->runner->Cancel(req->job_id());
  if (!job.ok()) return ToGrpcStatus(job.status());
  return ToGrpcStatus(FillJob(ctx_->store, *job, true, resp));
}

grpc::Status CalibrationServiceImpl::WatchJob(
    grpc::ServerContext* context, const calib::v1::WatchJobRequest* req,
    grpc::ServerWriter<calib::v1::WatchJobResponse>* writer) {
  if (req->job_id().empty()) return Invalid("job_id is empty");
  uint64_t version = ctx_->runner->version();
  std::string last_sent;
  while (true) {
    absl::StatusOr<storage::JobRecord> job = ctx_->store->GetJob(req->job_id());
    if (!job.ok()) return ToGrpcStatus(job.status());
    calib::v1::WatchJobResponse msg;
    const bool done = storage::IsTerminal(job->state);
    if (done) {
      if (absl::Status s = FillJob(ctx_->store, *job, true, msg.mutable_job()); !s.ok()) {
        return ToGrpcStatus(s);
      }
      *msg.mutable_progress() = msg.job().progress();
      msg.set_done(true);
      writer->Write(msg);
      return grpc::Status::OK;
    }
    JobToProto(*job, nullptr, msg.mutable_job());
    *msg.mutable_progress() = msg.job().progress();
    msg.clear_job();
    std::string key;
    msg.progress().SerializeToString(&key);
    if (key != last_sent) {
      if (!writer->Write(msg)) {
        return grpc::Status(grpc::StatusCode::CANCELLED, "the watcher went away");
      }
      last_sent = key;
    }
    if (context->IsCancelled()) {
      return grpc::Status(grpc::StatusCode::CANCELLED, "the watcher cancelled the call");
    }
    if (ctx_->runner->shutting_down()) {
      return grpc::Status(grpc::StatusCode::UNAVAILABLE,
                          "the server is shutting down; the job continues after its restart: "
                          "watch again then");
    }
    version = ctx_->runner->WaitForChange(version, absl::Milliseconds(250));
  }
}

grpc::Status CalibrationServiceImpl::GetJobResult(grpc::ServerContext*,
                                                  const calib::v1::GetJobResultRequest* req,
                                                  calib::v1::CalibrationResult* resp) {
  if (req->job_id().empty()) return Invalid("job_id is empty");
  absl::StatusOr<storage::JobRecord> job = ctx_->store->GetJob(req->job_id());
  if (!job.ok()) return ToGrpcStatus(job.status());
  if (job->state != storage::JobState::kSucceeded) {
    std::string why = storage::IsTerminal(job->state) ? absl::StrCat(" (", job->error_message, ")")
                                                      : std::string(": wait for it (WatchJob)");
    return grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                        absl::StrCat("job '", job->job_id, "' is ",
                                     storage::JobStateName(job->state), ", it has no result", why));
  }
  absl::StatusOr<storage::ResultRecord> r = ctx_->store->GetResult(req->job_id());
  if (!r.ok()) return ToGrpcStatus(r.status());
  if (!resp->ParseFromString(r->result_data)) {
    return grpc::Status(grpc::StatusCode::DATA_LOSS, "the stored result is corrupt");
  }
  return grpc::Status::OK;
}

}  // namespace calib::server
