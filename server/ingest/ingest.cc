#include "server/ingest/ingest.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <future>
#include <set>
#include <system_error>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/clock.h"
#include "calib/base/status_macros.h"
#include "calib/base/text.h"
#include "calib/calibration/options.h"
#include "calib/cloud/scan_io.h"
#include "calib/storage/scan_codec.h"
#include "server/convert.h"
#include "server/validation.h"

namespace calib::server {
namespace {

// The largest marker number of a measured capture (calibration::CalibrationOptions::
// kMaxExtraMarkers: the calibration takes at most that many offsets).
constexpr int kMaxMarker = static_cast<int>(calibration::CalibrationOptions::kMaxExtraMarkers);

// An InvalidArgument error from the scan's validation or estimation, said to have stored
// nothing; other errors as they are.
absl::Status NothingStored(const absl::Status& status) {
  if (!absl::IsInvalidArgument(status)) return status;
  return absl::InvalidArgumentError(absl::StrCat(status.message(), "; nothing was stored"));
}

// Runs the apex estimator on `cloud` and writes the outcome into `rec` (state,
// rejection_reason, apex_mm, feature_data). A scan without a usable jig (NotFound /
// FailedPrecondition from the estimator) is a REJECTED outcome, not an error; errors are
// InvalidArgument (bad cloud) and Internal. `reason` (optional) gets why it was rejected.
absl::Status EstimateInto(const IngestContext& ctx, const cloud::PointCloud& cloud,
                          const storage::SessionRecord& session, storage::CaptureRecord* rec,
                          RejectionReason* reason = nullptr) {
  feature::ApexOptions options;
  options.jig.leg_length_mm = session.jig_leg_length_mm;
  options.seed = ctx.config.feature_seed;
  absl::StatusOr<feature::ApexStrategy> strategy =
      feature::ParseApexStrategy(ctx.config.feature_strategy);
  if (strategy.ok()) options.strategy = *strategy;
  const absl::Time t0 = absl::Now();
  absl::StatusOr<feature::ApexResult> apex =
      ctx.estimate_apex ? ctx.estimate_apex(cloud, options) : feature::EstimateApex(cloud, options);
  const double estimate_ms = absl::ToDoubleMilliseconds(absl::Now() - t0);
  rec->feature_data.clear();
  rec->rejection_reason.clear();
  if (apex.ok()) {
    calib::v1::FeatureResult feature;
    FeatureToProto(*apex, estimate_ms, &feature);
    rec->state = storage::CaptureState::kAccepted;
    for (int i = 0; i < 3; ++i) rec->apex_mm[i] = apex->apex_mm[i];
    feature.SerializeToString(&rec->feature_data);
    return absl::OkStatus();
  }
  if (absl::IsNotFound(apex.status()) || absl::IsFailedPrecondition(apex.status())) {
    // The scan is fine as data but shows no usable jig: stored as rejected, with its scan.
    rec->state = storage::CaptureState::kRejected;
    rec->rejection_reason = std::string(apex.status().message());
    if (reason != nullptr) {
      *reason =
          absl::IsNotFound(apex.status()) ? RejectionReason::kNoJig : RejectionReason::kQualityGate;
    }
    for (double& a : rec->apex_mm) a = 0;
    return absl::OkStatus();
  }
  return apex.status();
}

// `v`'s components into `out` when each is a finite coordinate within 100 m; else
// InvalidArgument naming `field` and the component.
absl::Status CoordinatesMm(const calib::v1::Vec3& v, const std::string& field, double out[3]) {
  out[0] = v.x();
  out[1] = v.y();
  out[2] = v.z();
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(out[i]) || std::abs(out[i]) > 100'000) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s component %d = %g is not a finite coordinate within 100 m (mm expected)", field, i,
          out[i]));
    }
  }
  return absl::OkStatus();
}

// EncodeScan(raw, level) on its own thread; on the calling thread when no thread can be
// started (the result is the same, only later).
std::future<absl::StatusOr<storage::EncodedScan>> EncodeAsync(absl::string_view raw, int level) {
  auto encode = [raw, level] { return storage::EncodeScan(raw, level); };
  try {
    return std::async(std::launch::async, encode);
  } catch (const std::system_error&) {
    return std::async(std::launch::deferred, encode);
  }
}

}  // namespace

absl::StatusOr<ScanUpload> BeginScanUpload(const IngestContext& ctx,
                                           const calib::v1::UploadCaptureRequest* first) {
  if (first == nullptr) {
    return absl::InvalidArgumentError(
        "the upload stream is empty: send the header first, then the chunks");
  }
  if (!first->has_header()) {
    return absl::InvalidArgumentError(
        "the first message must be the header (session_id, pose_id, joints_deg, "
        "point_format, point_count), got a chunk");
  }
  const calib::v1::UploadCaptureHeader& header = first->header();
  ASSIGN_OR_RETURN(storage::SessionRecord session, LoadSession(*ctx.store, header.session_id()));
  RETURN_IF_ERROR(CheckJoints(header.joints_deg(), session));
  const UploadLimits limits{ctx.config.max_scan_points, ctx.config.max_chunk_bytes};
  ASSIGN_OR_RETURN(UploadAssembler assembler, UploadAssembler::Create(header, limits));
  RETURN_IF_ERROR(CheckPoseFree(*ctx.store, header.session_id(), header.pose_id()));
  UploadBudget::Reservation reservation;
  if (ctx.upload_budget != nullptr) {
    ASSIGN_OR_RETURN(reservation,
                     ctx.upload_budget->Reserve(kBytesPerPoint * header.point_count()));
  }
  return ScanUpload{header, std::move(session), std::move(assembler), absl::Now(),
                    std::move(reservation)};
}

absl::StatusOr<storage::CaptureRecord> FinishScanUpload(const IngestContext& ctx,
                                                        ScanUpload upload) {
  const absl::Time t_received = absl::Now();
  ASSIGN_OR_RETURN(PackedPoints points, std::move(upload.assembler).Finish());
  // Validated in place (non-finite points dropped): the assembled cloud is the one the
  // estimator reads and whose bytes are encoded (no copy of the scan).
  cloud::ValidationOptions validation;
  validation.max_points = static_cast<size_t>(ctx.config.max_scan_points);
  if (const absl::Status valid = cloud::ValidateCloud(points.cloud, validation); !valid.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(valid.message(), "; nothing was stored"));
  }

  const calib::v1::UploadCaptureHeader& header = upload.header;
  storage::CaptureRecord rec;
  rec.session_id = header.session_id();
  rec.pose_id = header.pose_id();
  rec.joints_deg.assign(header.joints_deg().begin(), header.joints_deg().end());
  rec.source = storage::CaptureSource::kScan;
  rec.point_count = header.point_count();
  const absl::Time t_estimate = absl::Now();
  // The scan is encoded for the store (byte shuffle + zstd, about as long as the estimate)
  // on a second thread while this one estimates the apex; both only read the points. The
  // future's destructor waits, so an early return below never leaves it running.
  std::future<absl::StatusOr<storage::EncodedScan>> encoding =
      EncodeAsync(points.bytes(), storage::kDefaultScanCompressionLevel);
  RejectionReason reason = RejectionReason::kNoJig;
  RETURN_IF_ERROR(NothingStored(EstimateInto(ctx, points.cloud, upload.session, &rec, &reason)));
  const absl::Time t_encoded = absl::Now();
  ASSIGN_OR_RETURN(const storage::EncodedScan scan, encoding.get());
  const absl::Time t_store = absl::Now();
  ASSIGN_OR_RETURN(storage::CaptureRecord stored, ctx.store->CreateCapture(rec, scan));
  if (ctx.metrics != nullptr) {
    ctx.metrics->AddUploadPoints(rec.point_count);
    if (stored.state == storage::CaptureState::kAccepted) {
      ctx.metrics->RecordCaptureAccepted(/*measured=*/false);
    } else {
      ctx.metrics->RecordCaptureRejected(reason);
    }
  }
  spdlog::debug(
      "upload {}/{}: {} points, receive {:.1f} ms, validate {:.1f} ms, estimate {:.1f} ms, "
      "then waited {:.1f} ms for the encoding, store {:.1f} ms, {}",
      rec.session_id, rec.pose_id, rec.point_count,
      absl::ToDoubleMilliseconds(t_received - upload.start),
      absl::ToDoubleMilliseconds(t_estimate - t_received),
      absl::ToDoubleMilliseconds(t_encoded - t_estimate),
      absl::ToDoubleMilliseconds(t_store - t_encoded),
      absl::ToDoubleMilliseconds(absl::Now() - t_store),
      rec.state == storage::CaptureState::kAccepted ? "accepted" : "rejected");
  return stored;
}

absl::StatusOr<storage::CaptureRecord> IngestUpload(
    const IngestContext& ctx, absl::Span<const calib::v1::UploadCaptureRequest> messages) {
  ASSIGN_OR_RETURN(ScanUpload upload,
                   BeginScanUpload(ctx, messages.empty() ? nullptr : &messages.front()));
  for (size_t i = 1; i < messages.size(); ++i) {
    RETURN_IF_ERROR(upload.assembler.Add(messages[i]));
  }
  return FinishScanUpload(ctx, std::move(upload));
}

absl::StatusOr<storage::CaptureRecord> IngestMeasured(
    const IngestContext& ctx, const calib::v1::AddMeasuredCaptureRequest& request) {
  ASSIGN_OR_RETURN(const storage::SessionRecord session,
                   LoadSession(*ctx.store, request.session_id()));
  RETURN_IF_ERROR(CheckJoints(request.joints_deg(), session));
  if (!request.has_apex_mm()) return absl::InvalidArgumentError("apex_mm is missing");
  storage::CaptureRecord rec;
  RETURN_IF_ERROR(CoordinatesMm(request.apex_mm(), "apex_mm", rec.apex_mm));
  std::set<int> markers;
  for (int k = 0; k < request.markers_size(); ++k) {
    const calib::v1::MarkerPoint& m = request.markers(k);
    if (m.marker() < 1 || m.marker() > kMaxMarker) {
      return absl::InvalidArgumentError(
          absl::StrFormat("markers[%d].marker = %d is not in [1, %d] (marker 0 is apex_mm)", k,
                          m.marker(), kMaxMarker));
    }
    if (!markers.insert(m.marker()).second) {
      return absl::InvalidArgumentError(
          absl::StrFormat("markers[%d]: marker %d is given twice", k, m.marker()));
    }
    if (!m.has_position_mm()) {
      return absl::InvalidArgumentError(absl::StrFormat("markers[%d].position_mm is missing", k));
    }
    storage::MarkerPointRecord r;
    r.marker = m.marker();
    RETURN_IF_ERROR(CoordinatesMm(m.position_mm(), absl::StrFormat("markers[%d].position_mm", k),
                                  r.position_mm));
    rec.markers.push_back(r);
  }
  RETURN_IF_ERROR(CheckPoseFree(*ctx.store, request.session_id(), request.pose_id()));
  rec.session_id = request.session_id();
  rec.pose_id = request.pose_id();
  rec.joints_deg.assign(request.joints_deg().begin(), request.joints_deg().end());
  rec.source = storage::CaptureSource::kMeasured;
  rec.state = storage::CaptureState::kAccepted;
  ASSIGN_OR_RETURN(storage::CaptureRecord stored, ctx.store->CreateCapture(rec));
  if (ctx.metrics != nullptr) ctx.metrics->RecordCaptureAccepted(/*measured=*/true);
  return stored;
}

absl::StatusOr<storage::CaptureRecord> ReprocessCapture(const IngestContext& ctx,
                                                        const std::string& session_id,
                                                        int pose_id) {
  ASSIGN_OR_RETURN(const storage::SessionRecord session, LoadSession(*ctx.store, session_id));
  ASSIGN_OR_RETURN(storage::CaptureRecord rec, ctx.store->GetCapture(session_id, pose_id));
  if (rec.source != storage::CaptureSource::kScan) {
    return absl::FailedPreconditionError(
        absl::StrFormat("capture %d of session '%s' was added from a measured "
                        "apex: it has no scan to re-process",
                        pose_id, base::QuoteForMessage(session_id)));
  }
  cloud::PointCloud cloud;
  {
    ASSIGN_OR_RETURN(const std::string raw, ctx.store->GetCaptureScan(session_id, pose_id));
    cloud.points.resize(raw.size() / kBytesPerPoint);
    std::memcpy(static_cast<void*>(cloud.points.data()), raw.data(),
                kBytesPerPoint * cloud.points.size());
  }  // the raw bytes are freed before the estimate
  cloud::ValidationOptions validation;
  validation.max_points = std::max<size_t>(cloud.size(), 1);
  RETURN_IF_ERROR(cloud::ValidateCloud(cloud, validation));
  RETURN_IF_ERROR(EstimateInto(ctx, cloud, session, &rec));
  return ctx.store->UpdateCaptureFeature(rec);
}

}  // namespace calib::server
