// The reflection walker of server/string_limits.h, the completeness of its table, and the
// worst-case size of a List page under those limits (computed here from the largest item
// the limits allow, independently of the page caps it checks).
#include <cstdint>
#include <cstdio>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "calib/kinematics/presets.h"
#include "calib/v1/capture.pb.h"
#include "calib/v1/compensation.pb.h"
#include "calib/v1/job.pb.h"
#include "calib/v1/planning.pb.h"
#include "calib/v1/robot.pb.h"
#include "calib/v1/session.pb.h"
#include "gmock/gmock.h"
#include "google/protobuf/descriptor.h"
#include "gtest/gtest.h"
#include "server/convert.h"
#include "server/robot_registry.h"
#include "server/string_limits.h"
#include "server/validation.h"

namespace calib::server {
namespace {

namespace pb = ::google::protobuf;
namespace v1 = ::calib::v1;
using ::testing::AllOf;
using ::testing::HasSubstr;

// A default gRPC client refuses a received message above 4 MiB.
constexpr std::size_t kClientMaxMessageBytes = 4u << 20;

TEST(CheckRequestLimits, ValuesAtTheLimitPassAndOneByteMoreNamesTheFieldAndTheLimit) {
  v1::CreateSessionRequest req;
  req.set_robot_model(std::string(kIdMaxBytes, 'r'));
  req.set_display_name(std::string(kLabelMaxBytes, 'd'));
  EXPECT_TRUE(CheckRequestLimits(req).ok());

  req.set_display_name(std::string(kLabelMaxBytes + 1, 'd'));
  const absl::Status s = CheckRequestLimits(req);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), AllOf(HasSubstr("CreateSessionRequest.display_name"),
                                 HasSubstr("257 bytes"), HasSubstr("limit of 256 bytes")));
  EXPECT_THAT(std::string(s.message()), ::testing::Not(HasSubstr("ddd")));  // value not quoted
}

TEST(CheckRequestLimits, NestedRepeatedStringsAreEachChecked) {
  v1::SubmitCalibrationRequest req;
  req.set_session_id("s-1");
  req.mutable_options()->add_pinned_parameters("d1");
  req.mutable_options()->add_pinned_parameters(std::string(kIdMaxBytes + 1, 'p'));
  const absl::Status s = CheckRequestLimits(req);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), AllOf(HasSubstr("SubmitCalibrationRequest.options.pinned_parameters[1]"),
                                 HasSubstr("limit of 128 bytes")));
}

TEST(CheckRequestLimits, RepeatedFieldsAreCounted) {
  v1::SubmitCalibrationRequest req;
  for (int i = 0; i < kPoseIdsMaxCount; ++i) req.mutable_split()->add_test_pose_ids(i);
  EXPECT_TRUE(CheckRequestLimits(req).ok());
  req.mutable_split()->add_test_pose_ids(-1);
  absl::Status s = CheckRequestLimits(req);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), AllOf(HasSubstr("SubmitCalibrationRequest.split.test_pose_ids"),
                                 HasSubstr("1025 values"), HasSubstr("limit of 1024")));

  v1::AddMeasuredCaptureRequest capture;
  for (int i = 0; i <= kJointsMaxCount; ++i) capture.add_joints_deg(1.0);
  s = CheckRequestLimits(capture);
  EXPECT_THAT(s.message(), HasSubstr("AddMeasuredCaptureRequest.joints_deg has 13 values"));

  v1::SubmitCalibrationRequest names;
  for (int i = 0; i <= kParameterNamesMaxCount; ++i)
    names.mutable_options()->add_freed_parameters("a2");
  EXPECT_THAT(CheckRequestLimits(names).message(),
              HasSubstr("SubmitCalibrationRequest.options.freed_parameters has 65 values"));
}

TEST(CheckRequestLimits, StreamHeaderIsCheckedButScanDataIsNot) {
  v1::UploadCaptureRequest header;
  header.mutable_header()->set_session_id(std::string(9 * 1024, 's'));
  EXPECT_THAT(CheckRequestLimits(header).message(),
              HasSubstr("UploadCaptureRequest.header.session_id is 9216 bytes"));

  v1::UploadCaptureRequest chunk;
  chunk.set_chunk(std::string(2 << 20, '\0'));
  EXPECT_TRUE(CheckRequestLimits(chunk).ok());
  // The same bytes field under a table that limits it: bytes are checked like strings.
  FieldLimits limits;
  limits["calib.v1.UploadCaptureRequest.chunk"] = FieldLimit{10, 1, "test bytes"};
  const absl::Status s = CheckFieldLimits(chunk, limits);
  EXPECT_THAT(s.message(), AllOf(HasSubstr("UploadCaptureRequest.chunk is 2097152 bytes"),
                                 HasSubstr("limit of 10 bytes for test bytes")));
}

TEST(CheckFieldLimits, AFieldMissingFromTheTableGetsTheStrictDefault) {
  v1::CreateSessionRequest req;
  req.set_display_name(std::string(kIdMaxBytes + 1, 'd'));  // within its real limit (256)
  EXPECT_TRUE(CheckRequestLimits(req).ok());
  EXPECT_THAT(CheckFieldLimits(req, FieldLimits{}).message(),
              HasSubstr("limit of 128 bytes for a value"));
}

// Every string, bytes and repeated field reachable from the request of every calib.v1
// method: a new field must get a deliberate limit in the table.
void CollectLimitedFields(const pb::Descriptor& d, std::set<std::string>& out,
                          std::set<std::string>& seen) {
  if (!seen.insert(d.full_name()).second) return;
  for (int i = 0; i < d.field_count(); ++i) {
    const pb::FieldDescriptor& f = *d.field(i);
    if (f.is_repeated() || f.type() == pb::FieldDescriptor::TYPE_STRING ||
        f.type() == pb::FieldDescriptor::TYPE_BYTES) {
      out.insert(f.full_name());
    }
    if (f.cpp_type() == pb::FieldDescriptor::CPPTYPE_MESSAGE) {
      CollectLimitedFields(*f.message_type(), out, seen);
    }
  }
}

TEST(RequestFieldLimits, EveryFieldOfEveryRequestHasAnEntryAndEveryEntryIsAField) {
  const pb::FileDescriptor* files[] = {
      v1::RobotModel::descriptor()->file(), v1::Session::descriptor()->file(),
      v1::Capture::descriptor()->file(), v1::Job::descriptor()->file(),
      v1::PlanPosesRequest::descriptor()->file(), v1::CompensateRequest::descriptor()->file()};
  std::set<std::string> fields;
  std::set<std::string> seen;
  int methods = 0;
  for (const pb::FileDescriptor* file : files) {
    ASSERT_EQ(file->service_count(), 1) << file->name();
    const pb::ServiceDescriptor& service = *file->service(0);
    for (int m = 0; m < service.method_count(); ++m, ++methods) {
      CollectLimitedFields(*service.method(m)->input_type(), fields, seen);
    }
  }
  // robots, sessions, captures, jobs (with GetJobReport and Verify), planning, compensation
  EXPECT_EQ(methods, 3 + 4 + 6 + 8 + 1 + 1);
  const FieldLimits& table = RequestFieldLimits();
  for (const std::string& f : fields) EXPECT_TRUE(table.contains(f)) << f << " has no limit";
  for (const auto& [name, limit] : table) {
    EXPECT_TRUE(fields.count(name) == 1) << name << " is not a field of a request";
  }
}

TEST(PageSize, IsClampedToTheListsCap) {
  EXPECT_EQ(*PageSize(0, 50, kMaxJobsPage), 50);
  EXPECT_EQ(*PageSize(5000, 50, kMaxJobsPage), kMaxJobsPage);
  EXPECT_EQ(*PageSize(7, 50, kMaxJobsPage), 7);
  EXPECT_FALSE(PageSize(-1, 50, kMaxJobsPage).ok());
}

// The largest values of the scalar types (longest encodings).
constexpr int32_t kI32 = std::numeric_limits<int32_t>::min();  // 10-byte varint
constexpr int64_t kI64 = std::numeric_limits<int64_t>::min();
constexpr double kD = -1.2345678901234567e300;

std::string S(std::size_t n) { return std::string(n, 'x'); }

void WorstTimestamp(google::protobuf::Timestamp* t) {
  t->set_seconds(kI64);
  t->set_nanos(kI32);
}

void WorstVec(v1::Vec3* v) {
  v->set_x(kD);
  v->set_y(kD);
  v->set_z(kD);
}

// The largest Session: ids at the id limit (the server's are shorter), the longest
// display name.
v1::Session WorstSession() {
  v1::Session s;
  s.set_session_id(S(kIdMaxBytes));
  s.set_display_name(S(kLabelMaxBytes));
  s.set_robot_model(S(kIdMaxBytes));
  s.mutable_jig()->set_leg_length_mm(kD);
  WorstTimestamp(s.mutable_create_time());
  s.set_capture_count(kI32);
  s.set_accepted_capture_count(kI32);
  s.set_joint_count(kI32);
  return s;
}

// The largest Capture as CaptureToProto writes it (the reason cut to kReasonMaxBytes).
v1::Capture WorstCapture() {
  storage::CaptureRecord r;
  r.session_id = S(kIdMaxBytes);
  r.pose_id = kI32;
  r.joints_deg.assign(kJointsMaxCount, kD);
  r.rejection_reason = S(10 * kReasonMaxBytes);
  v1::Capture c;
  CaptureToProto(r, &c);
  EXPECT_EQ(c.rejection_reason().size(), kReasonMaxBytes);
  c.set_source(v1::CAPTURE_SOURCE_MEASURED);
  c.set_state(v1::CAPTURE_STATE_REJECTED);
  WorstVec(c.mutable_apex_mm());
  v1::FeatureResult* f = c.mutable_feature();
  for (v1::Vec3* v :
       {f->mutable_apex_mm(), f->mutable_axis_x(), f->mutable_axis_y(), f->mutable_axis_z()}) {
    WorstVec(v);
  }
  for (int i = 0; i < 3; ++i) {
    WorstVec(f->add_face_normals());
    f->add_faces()->set_point_count(kI32);
    f->mutable_faces(i)->set_rms_residual_mm(kD);
  }
  f->set_orthogonality_error_deg(kD);
  f->set_condition_number(kD);
  f->set_rms_residual_mm(kD);
  f->set_points_used(kI64);
  f->set_points_in(kI64);
  f->set_estimate_ms(kD);
  c.set_point_count(kI64);
  WorstTimestamp(c.mutable_create_time());
  return c;
}

// The largest request CheckRequestLimits lets through.
v1::SubmitCalibrationRequest WorstSubmit() {
  v1::SubmitCalibrationRequest q;
  q.set_session_id(S(kIdMaxBytes));
  q.set_display_name(S(kLabelMaxBytes));
  q.set_deadline_seconds(kD);
  v1::CalibrationOptions* o = q.mutable_options();
  o->set_method(v1::METHOD_LEVENBERG_MARQUARDT);
  o->set_pairs(v1::PAIR_MODE_ALL_PAIRS);
  o->set_model(v1::MEASUREMENT_MODEL_POSITION);
  o->set_loss(v1::LOSS_CAUCHY);
  o->set_loss_scale_mm(kD);
  o->set_max_iterations(kI32);
  o->set_function_tolerance(kD);
  o->set_parameter_tolerance(kD);
  o->set_gradient_tolerance(kD);
  o->set_k_folds(kI32);
  o->set_identifiability_threshold(kD);
  o->set_min_pose_separation_deg(kD);
  o->set_check_joint_limits(true);
  for (int i = 0; i < kParameterNamesMaxCount; ++i) {
    o->add_pinned_parameters(S(kIdMaxBytes));
    o->add_freed_parameters(S(kIdMaxBytes));
  }
  v1::Split* sp = q.mutable_split();
  sp->set_test_fraction(kD);
  sp->set_seed(std::numeric_limits<uint64_t>::max());
  sp->set_reference_pose_id(kI32);
  for (int i = 0; i < kPoseIdsMaxCount; ++i) {
    sp->add_test_pose_ids(kI32);
    sp->add_train_pose_ids(kI32);
  }
  EXPECT_TRUE(CheckRequestLimits(q).ok()) << CheckRequestLimits(q);
  return q;
}

// The largest Job in a ListJobs page as JobToProto writes it (no result; the error cut to
// kTextMaxBytes), with the request echoed.
v1::Job WorstListedJob() {
  storage::JobRecord r;
  r.job_id = S(kIdMaxBytes);
  r.session_id = S(kIdMaxBytes);
  r.display_name = S(kLabelMaxBytes);
  r.state = storage::JobState::kFailed;
  r.error_code = kI32;
  r.error_message = S(10 * kTextMaxBytes);
  r.iteration = kI32;
  r.max_iterations = kI32;
  r.rms_mm = kD;
  r.stage = S(kIdMaxBytes);  // the server's stage texts ("fold 3 of 10: identifying")
  WorstSubmit().SerializeToString(&r.request_data);
  r.create_time_ms = r.start_time_ms = r.end_time_ms = std::numeric_limits<int64_t>::max() / 2;
  r.attempt = kI32;
  r.capture_count = kI32;
  v1::Job j;
  JobToProto(r, nullptr, &j);
  EXPECT_EQ(j.error().message().size(), kTextMaxBytes);
  EXPECT_EQ(j.request().split().test_pose_ids_size(), kPoseIdsMaxCount);
  j.mutable_progress()->set_test_rms_mm(kD);
  return j;
}

// The largest custom robot model: 12 links, the longest name, every value long.
v1::RobotModel WorstRobotModel() {
  kinematics::RobotModel m = kinematics::Rb5_850();
  m.name = S(kIdMaxBytes);
  m.links.resize(12);
  for (kinematics::Link& l : m.links) {
    l = {.a_mm = -9999.123456789012,
         .alpha_deg = -359.12345678901234,
         .d_mm = -9999.123456789012,
         .theta_offset_deg = -359.12345678901234,
         .beta_deg = -359.12345678901234,
         .joint_min_deg = -99999.123456789012,
         .joint_max_deg = -99998.123456789012};
  }
  m.tool_mm = Eigen::Vector3d(-9999.123456789012, -9999.123456789012, -9999.123456789012);
  m.base_xyz_mm = m.tool_mm;  // the base transform's fields too
  m.base_rpy_deg = Eigen::Vector3d(-359.12345678901234, -359.12345678901234, -359.12345678901234);
  EXPECT_TRUE(m.Validate().ok()) << m.Validate();
  v1::RobotModel p;
  ModelToProto(m, false, "custom model", &p);
  return p;
}

TEST(ListPageWorstCase, AFullPageOfTheLargestItemsFitsADefaultClient) {
  v1::ListSessionsResponse sessions;
  for (int i = 0; i < kMaxSessionsPage; ++i) *sessions.add_sessions() = WorstSession();
  sessions.set_next_page_token(S(kIdMaxBytes));
  v1::ListCapturesResponse captures;
  for (int i = 0; i < kMaxCapturesPage; ++i) *captures.add_captures() = WorstCapture();
  captures.set_next_page_token(S(kIdMaxBytes));
  v1::ListJobsResponse jobs;
  for (int i = 0; i < kMaxJobsPage; ++i) *jobs.add_jobs() = WorstListedJob();
  jobs.set_next_page_token(S(kIdMaxBytes));
  v1::ListRobotModelsResponse robots;
  for (int i = 0; i < kMaxCustomRobotModels + 3; ++i)
    *robots.add_robot_models() = WorstRobotModel();

  const std::pair<const char*, std::size_t> pages[] = {{"ListSessions", sessions.ByteSizeLong()},
                                                       {"ListCaptures", captures.ByteSizeLong()},
                                                       {"ListJobs", jobs.ByteSizeLong()},
                                                       {"ListRobotModels", robots.ByteSizeLong()}};
  for (const auto& [name, bytes] : pages) {
    // The figures docs/server.md quotes.
    std::printf("%s: largest page %zu bytes (%.2f MiB)\n", name, bytes,
                static_cast<double>(bytes) / (1 << 20));
    EXPECT_LT(bytes, kClientMaxMessageBytes) << name;
  }
}

}  // namespace
}  // namespace calib::server
