#include "server/metrics.h"

#include <prometheus/counter.h>
#include <prometheus/family.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>
#include <spdlog/spdlog.h>

#include <string>
#include <utility>
#include <vector>

namespace calib::server {
namespace {

// Seconds. RPCs: from a 1 ms Get to a long WatchJob stream or a 5M-point upload.
const prometheus::Histogram::BucketBoundaries kRpcBuckets = {
    0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60, 300};
// Calibration jobs: milliseconds (64 poses, LM) to the longest deadlines.
const prometheus::Histogram::BucketBoundaries kJobBuckets = {0.01, 0.05, 0.1, 0.5, 1,   5,    10,
                                                             30,   60,   120, 300, 600, 1800, 3600};
// Store calls: 0.1 ms reads to seconds-long waits for a lock.
const prometheus::Histogram::BucketBoundaries kStoreBuckets = {
    0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5};

std::string CodeName(absl::StatusCode code) { return absl::StatusCodeToString(code); }

prometheus::MetricFamily GaugeFamily(const char* name, const char* help, int64_t value) {
  prometheus::MetricFamily family;
  family.name = name;
  family.help = help;
  family.type = prometheus::MetricType::Gauge;
  prometheus::ClientMetric metric;
  metric.gauge.value = static_cast<double>(value);
  family.metric.push_back(std::move(metric));
  return family;
}

prometheus::Family<prometheus::Counter>& Counters(prometheus::Registry& r, const char* name,
                                                  const char* help) {
  return prometheus::BuildCounter().Name(name).Help(help).Register(r);
}

prometheus::Family<prometheus::Histogram>& Histograms(prometheus::Registry& r, const char* name,
                                                      const char* help) {
  return prometheus::BuildHistogram().Name(name).Help(help).Register(r);
}

}  // namespace

Metrics::Metrics() : registry_(std::make_shared<prometheus::Registry>()) {
  prometheus::Registry& r = *registry_;
  rpc_handled_ = &Counters(r, "calib_rpc_handled_total",
                           "RPCs completed by calibd, by service, method and gRPC status code");
  rpc_duration_ = &Histograms(r, "calib_rpc_duration_seconds",
                              "Time from the start of an RPC to its status, by service, method "
                              "and gRPC status code (a stream: the whole stream)");
  upload_bytes_ = &Counters(r, "calib_upload_received_bytes_total",
                            "Bytes of UploadCapture chunks received, whatever the upload's "
                            "outcome")
                       .Add({});
  upload_points_ = &Counters(r, "calib_upload_points_total",
                             "Points of uploaded scans received whole and stored (accepted or "
                             "rejected)")
                        .Add({});
  auto& accepted = Counters(r, "calib_captures_accepted_total",
                            "New captures stored ACCEPTED, by source (scan: an upload whose "
                            "jig was found; measured: AddMeasuredCapture)");
  captures_accepted_scan_ = &accepted.Add({{"source", "scan"}});
  captures_accepted_measured_ = &accepted.Add({{"source", "measured"}});
  auto& rejected = Counters(r, "calib_captures_rejected_total",
                            "Uploaded scans stored REJECTED, by reason (no_jig: no cube-corner "
                            "jig found; quality_gate: a quality gate of the fit failed)");
  captures_rejected_no_jig_ = &rejected.Add({{"reason", "no_jig"}});
  captures_rejected_quality_gate_ = &rejected.Add({{"reason", "quality_gate"}});
  jobs_finished_ = &Counters(r, "calib_jobs_finished_total",
                             "Calibration jobs that ended, by outcome (succeeded, failed, "
                             "cancelled)");
  job_duration_ = &Histograms(r, "calib_job_duration_seconds",
                              "Run time of ended calibration jobs (start of the last attempt to "
                              "end), by outcome; jobs cancelled while queued are not in it");
  store_duration_ = &Histograms(r, "calib_store_operation_duration_seconds",
                                "Time of each call of the store (SQLite or PostgreSQL), by "
                                "operation");
  store_errors_ =
      &Counters(r, "calib_store_errors_total",
                "Store calls that returned an error, by operation and status code "
                "(every code but OK, so also the answers NOT_FOUND and ALREADY_EXISTS)");
  collect_errors_ = &Counters(r, "calib_metrics_collect_errors_total",
                              "Scrapes whose job gauges could not be read from the store "
                              "(the gauges are missing from those scrapes)")
                         .Add({});
}

Metrics::~Metrics() = default;

void Metrics::RecordRpc(std::string_view service, std::string_view method, absl::StatusCode code,
                        absl::Duration duration) {
  const prometheus::Labels labels = {
      {"service", std::string(service)}, {"method", std::string(method)}, {"code", CodeName(code)}};
  rpc_handled_->Add(labels).Increment();
  rpc_duration_->Add(labels, kRpcBuckets).Observe(absl::ToDoubleSeconds(duration));
}

void Metrics::AddUploadBytes(int64_t bytes) {
  if (bytes > 0) upload_bytes_->Increment(static_cast<double>(bytes));
}

void Metrics::AddUploadPoints(int64_t points) {
  if (points > 0) upload_points_->Increment(static_cast<double>(points));
}

void Metrics::RecordCaptureAccepted(bool measured) {
  (measured ? captures_accepted_measured_ : captures_accepted_scan_)->Increment();
}

void Metrics::RecordCaptureRejected(RejectionReason reason) {
  (reason == RejectionReason::kNoJig ? captures_rejected_no_jig_ : captures_rejected_quality_gate_)
      ->Increment();
}

void Metrics::RecordJobFinished(std::string_view outcome, const absl::Duration* run_time) {
  const prometheus::Labels labels = {{"outcome", std::string(outcome)}};
  jobs_finished_->Add(labels).Increment();
  if (run_time != nullptr) {
    job_duration_->Add(labels, kJobBuckets).Observe(absl::ToDoubleSeconds(*run_time));
  }
}

void Metrics::RecordStoreCall(std::string_view operation, absl::Duration duration,
                              absl::StatusCode code) {
  store_duration_->Add({{"operation", std::string(operation)}}, kStoreBuckets)
      .Observe(absl::ToDoubleSeconds(duration));
  if (code != absl::StatusCode::kOk) {
    store_errors_->Add({{"operation", std::string(operation)}, {"code", CodeName(code)}})
        .Increment();
  }
}

void Metrics::SetJobCountSource(std::function<absl::StatusOr<JobCounts>()> source) {
  std::lock_guard<std::mutex> lock(source_mu_);
  job_count_source_ = std::move(source);
}

std::vector<prometheus::MetricFamily> Metrics::Collect() const {
  std::function<absl::StatusOr<JobCounts>()> source;
  {
    std::lock_guard<std::mutex> lock(source_mu_);
    source = job_count_source_;
  }
  std::vector<prometheus::MetricFamily> gauges;
  if (source) {
    absl::StatusOr<JobCounts> counts = source();
    if (counts.ok()) {
      gauges.push_back(GaugeFamily("calib_jobs_queued",
                                   "Calibration jobs QUEUED in the store (the job queue depth; "
                                   "replicas sharing a database all report the same)",
                                   counts->queued));
      gauges.push_back(GaugeFamily("calib_jobs_running",
                                   "Calibration jobs RUNNING in the store (on any replica)",
                                   counts->running));
    } else {
      collect_errors_->Increment();
      spdlog::warn("metrics: the job gauges could not be read: {}", counts.status().ToString());
    }
  }
  std::vector<prometheus::MetricFamily> families = registry_->Collect();
  families.insert(families.end(), gauges.begin(), gauges.end());
  return families;
}

std::string Metrics::Serialize() const { return prometheus::TextSerializer().Serialize(Collect()); }

}  // namespace calib::server
