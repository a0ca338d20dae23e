// Job-level sections: what happened to a job that did not succeed, provenance, and the
// shared label helpers.
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "absl/time/time.h"
#include "html.h"
#include "sections.h"

namespace calib::report::internal {
namespace {

std::string RequestJson(const calib::v1::SubmitCalibrationRequest& request) {
  google::protobuf::util::JsonPrintOptions o;
  o.add_whitespace = true;
  o.preserve_proto_field_names = true;
  std::string out;
  if (!google::protobuf::util::MessageToJsonString(request, &out, o).ok()) {
    return "(the request could not be printed)";
  }
  return out;
}

// FNV-1a 64, fed with the bytes of plain values.
class Fnv1a {
 public:
  template <typename T>
  void Add(const T& value) {
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    for (unsigned char b : bytes) hash_ = (hash_ ^ b) * 0x100000001b3ULL;
  }
  uint64_t hash() const { return hash_; }

 private:
  uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace

std::string EnumLabel(const std::string& proto_name, absl::string_view prefix,
                      absl::string_view unspecified) {
  std::string s(absl::StripPrefix(proto_name, prefix));
  if (s == "UNSPECIFIED" || s.empty()) return std::string(unspecified);
  for (char& c : s)
    c = c == '_' ? ' ' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string TimeText(const google::protobuf::Timestamp& t) {
  if (t.seconds() == 0 && t.nanos() == 0) return "-";
  const absl::Time at = absl::FromUnixSeconds(t.seconds()) + absl::Nanoseconds(t.nanos());
  return absl::FormatTime("%Y-%m-%dT%H:%M:%E3SZ", at, absl::UTCTimeZone());
}

std::string JobStateSection(const calib::v1::Job& job) {
  const std::string state =
      EnumLabel(calib::v1::JobState_Name(job.state()), "JOB_STATE_", "unknown");
  std::vector<std::pair<std::string, std::string>> kv = {{"state", Escape(state)}};
  std::string lead;
  if (job.state() == calib::v1::JOB_STATE_FAILED || job.state() == calib::v1::JOB_STATE_CANCELLED) {
    const auto code = static_cast<absl::StatusCode>(job.error().code());
    lead =
        absl::StrCat("<p class=\"failure\">The job ", Escape(state), " with ",
                     Escape(absl::StatusCodeToString(code)), ": ", Escape(job.error().message()),
                     "</p>\n<p>There is no calibration result, so the report has no plots.</p>\n");
    kv.push_back({"error code", absl::StrCat(job.error().code(), " (",
                                             Escape(absl::StatusCodeToString(code)), ")")});
    kv.push_back({"error message", Escape(job.error().message())});
  } else {
    lead =
        absl::StrCat("<p>The job is not done yet (", Escape(state),
                     "); the report shows its progress. Generate it again when it is done.</p>\n");
  }
  const calib::v1::JobProgress& p = job.progress();
  kv.push_back({"last stage", Escape(p.stage())});
  kv.push_back({"iteration", absl::StrCat(p.iteration(), " of ", p.max_iterations())});
  if (p.rms_mm() > 0) kv.push_back({"training RMS then", absl::StrCat(Num(p.rms_mm()), " mm")});
  kv.push_back({"attempts", absl::StrCat(job.attempt())});
  kv.push_back({"captures", absl::StrCat(job.capture_count())});
  return Section("job-state", "What happened", lead + KeyValues(kv));
}

std::string DatasetFingerprint(const std::vector<const calib::v1::Capture*>& captures) {
  std::vector<const calib::v1::Capture*> sorted = captures;
  std::sort(sorted.begin(), sorted.end(),
            [](const auto* a, const auto* b) { return a->pose_id() < b->pose_id(); });
  Fnv1a h;
  for (const calib::v1::Capture* c : sorted) {
    h.Add(c->pose_id());
    h.Add(static_cast<int>(c->state()));
    for (double q : c->joints_deg()) h.Add(q);
    h.Add(c->apex_mm().x());
    h.Add(c->apex_mm().y());
    h.Add(c->apex_mm().z());
  }
  return absl::StrFormat("fnv1a64:%016x", h.hash());
}

std::string ProvenanceSection(const ReportInput& input, absl::Time generated_at) {
  const calib::v1::Job& job = *input.job;
  std::string dataset = "(no captures given)";
  if (!input.captures.empty()) {
    dataset = absl::StrCat(DatasetFingerprint(input.captures), " over ", input.captures.size(),
                           " captures (pose id, state, joints, apex)");
  }
  std::string body = KeyValues({
      {"calib version", Escape(CALIB_VERSION)},
      {"charts", "Vega 5 (Debian libjs-vega), embedded"},
      {"job", absl::StrCat(Escape(job.job_id()), " (attempt ", job.attempt(), ")")},
      {"submitted", Escape(TimeText(job.create_time()))},
      {"started", Escape(TimeText(job.start_time()))},
      {"ended", Escape(TimeText(job.end_time()))},
      {"report generated",
       Escape(absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", generated_at, absl::UTCTimeZone()))},
      {"dataset fingerprint", Escape(dataset)},
  });
  body += "<h3>Request (options and split as submitted)</h3>\n<pre>" +
          Escape(RequestJson(job.request())) + "</pre>\n";
  return Section("provenance", "Provenance", body);
}

}  // namespace calib::report::internal
