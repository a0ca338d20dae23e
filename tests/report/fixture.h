// Inputs for the report tests: a job built by hand with known numbers (a one-joint arm
// whose distance errors have a closed form) and a job from a real run (virtual cell ->
// rendered scans -> feature estimation -> calibration -> the server's proto conversion).
#ifndef CALIB_TESTS_REPORT_FIXTURE_H_
#define CALIB_TESTS_REPORT_FIXTURE_H_

#include <deque>
#include <string>
#include <vector>

#include "calib/cloud/point_cloud.h"
#include "calib/report/report.h"
#include "calib/sim/cell.h"
#include "calib/v1/capture.pb.h"
#include "calib/v1/job.pb.h"
#include "calib/v1/robot.pb.h"
#include "calib/v1/session.pb.h"

namespace calib::report::testing {

// Owns the messages a ReportInput points to.
struct JobData {
  calib::v1::Job job;
  calib::v1::Session session;
  calib::v1::RobotModel robot;
  std::deque<calib::v1::Capture> captures;

  ReportInput Input() const;
};

// One-joint arm, link length a (tool at the link end, frame = base): the tool point at q is
// (a cos q, a sin q, 0). Nominal a = 100 mm, calibrated a = 100.5 mm, measured apexes from
// a = 101 mm (shifted by (5, -3, 700) mm: a scanner frame). Reference pose 0 at q = 0;
// training poses 1-4 at q = 10, 20, 30, 40 deg; held-out poses 5, 6 at 50, 60 deg; pose 7
// is rejected. So the distance error of pose k is (101 - a) * 2 sin(q_k / 2): 1x chord
// before, 0.5x chord after. The statistics in the result are computed from that formula.
JobData HandMadeJob();

// The chord 2 sin(q/2) of the fixture above for pose k (1..6).
double HandMadeChord(int pose_id);

// Turns `d`'s job into one that ended without a result: `state` (FAILED or CANCELLED)
// with error `code` (google.rpc numbering) and `message`.
void EndUnsuccessfully(calib::v1::JobState state, int code, const std::string& message, JobData* d);

// The simulated paper cell of RealRunJob: seed 17, 64 poses, rendered scans of 6000 points
// with 0.02 mm noise (no extra apex noise: the measurement is the feature estimate).
sim::CellOptions RenderedCellOptions();

// A scan of a flat plate 700 mm from the scanner (3000 points): no jig, rejected.
cloud::PointCloud FlatPlate();

// A real calibration of the simulated paper cell: 64 poses with rendered scans, features
// estimated, one extra capture rejected by the estimator, LM with 4-fold validation.
JobData RealRunJob();

}  // namespace calib::report::testing

#endif  // CALIB_TESTS_REPORT_FIXTURE_H_
