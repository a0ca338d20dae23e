// cell_controller: what a robot cell integrator starts from.
//
// A cell controller moves the arm through a list of poses, reads the joint angles from the
// robot controller, triggers the 3D scanner, and streams each scan to calibd. When every
// pose is captured it submits a calibration job, waits for it, and saves the calibrated
// model. This example reads the poses and scans from a dataset directory (poses.csv:
// `pose,scan,q1_deg..q6_deg`, scans as PLY/PCD/XYZ; see docs/client.md) so that it runs
// without a robot; replace ReadPoses() and the file upload with your robot and scanner
// SDK calls (UploadCapture takes a float buffer, so a scanner's point array can be sent
// without writing a file).
//
//   cell_controller --server 127.0.0.1:50051 --robot rb5-850 DATASET_DIR [MODEL_OUT]
//
// Build against an installed calib:
//
//   find_package(calib REQUIRED)
//   target_link_libraries(my_cell PRIVATE calib::client)
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "calib/client/client.h"

namespace {

struct Pose {
  int id = 0;
  std::string scan_file;
  std::vector<double> joints_deg;
};

// Minimal poses.csv reader (header `pose,scan,q1_deg,...`): a real cell gets these from
// its pose list and the robot controller instead.
bool ReadPoses(const std::string& dir, std::vector<Pose>* poses, std::string* error) {
  std::ifstream in(dir + "/poses.csv");
  if (!in) {
    *error = "cannot open " + dir + "/poses.csv";
    return false;
  }
  std::string line;
  bool header = true;
  int row = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::stringstream ss(line);
    std::string cell;
    Pose pose;
    pose.id = row++;
    std::getline(ss, cell, ',');  // the dataset's pose name; we number poses 0, 1, ...
    std::getline(ss, pose.scan_file, ',');
    while (std::getline(ss, cell, ',')) {
      char* end = nullptr;
      const double q = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str()) {
        *error = "poses.csv row " + std::to_string(row) + ": '" + cell + "' is not a number";
        return false;
      }
      pose.joints_deg.push_back(q);
    }
    poses->push_back(pose);
  }
  return true;
}

int Die(const std::string& what, const absl::Status& status) {
  std::cerr << "cell_controller: " << what << ": " << status << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string server = "127.0.0.1:50051", robot = "rb5-850", dir, model_out;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--server") && i + 1 < argc) {
      server = argv[++i];
    } else if (!std::strcmp(argv[i], "--robot") && i + 1 < argc) {
      robot = argv[++i];
    } else if (dir.empty()) {
      dir = argv[i];
    } else {
      model_out = argv[i];
    }
  }
  if (dir.empty()) {
    std::cerr << "usage: cell_controller [--server HOST:PORT] [--robot MODEL] DATASET_DIR "
                 "[MODEL_OUT]\n";
    return 2;
  }

  // 1. Connect (waits until calibd answers, or fails with UNAVAILABLE).
  calib::client::ConnectionOptions options;
  options.call_timeout = absl::Seconds(30);
  absl::StatusOr<calib::client::Client> client = calib::client::Client::Connect(server, options);
  if (!client.ok()) return Die("connect", client.status());

  // 2. One session per calibration campaign of one robot.
  absl::StatusOr<calib::v1::Session> session = client->CreateSession(robot, "cell controller");
  if (!session.ok()) return Die("create session", session.status());
  std::cout << "session " << session->session_id() << "\n";

  // 3. Per pose: move, read joints, scan, upload. A rejected scan is not an error of the
  //    call: the capture says why, and uploading again at that pose replaces it.
  std::vector<Pose> poses;
  std::string error;
  if (!ReadPoses(dir, &poses, &error)) {
    std::cerr << "cell_controller: " << error << "\n";
    return 1;
  }
  int accepted = 0;
  for (const Pose& pose : poses) {
    absl::StatusOr<calib::v1::Capture> capture = client->UploadCaptureFile(
        session->session_id(), pose.id, pose.joints_deg, dir + "/" + pose.scan_file);
    if (!capture.ok()) return Die("upload pose " + std::to_string(pose.id), capture.status());
    if (capture->state() == calib::v1::CAPTURE_STATE_ACCEPTED) {
      ++accepted;
      std::printf("pose %3d  apex %10.4f %10.4f %10.4f mm  (%.1f ms)\n", pose.id,
                  capture->apex_mm().x(), capture->apex_mm().y(), capture->apex_mm().z(),
                  capture->feature().estimate_ms());
    } else {
      std::printf("pose %3d  rejected: %s\n", pose.id, capture->rejection_reason().c_str());
    }
  }
  std::cout << accepted << " of " << poses.size() << " scans accepted\n";

  // 4. Calibrate: the job is created at once; errors while it runs are in the job.
  absl::StatusOr<calib::v1::Job> job = client->SubmitCalibration(session->session_id());
  if (!job.ok()) return Die("submit", job.status());
  absl::StatusOr<calib::v1::Job> done =
      client->Wait(job->job_id(), [](const calib::v1::JobProgress& p) {
        std::printf("  %s iteration %d rms %.4f mm\n",
                    calib::client::JobStateName(p.state()).c_str(), p.iteration(), p.rms_mm());
        return true;
      });
  if (!done.ok()) return Die("wait", done.status());
  if (done->state() != calib::v1::JOB_STATE_SUCCEEDED) {
    std::cerr << "cell_controller: job " << done->job_id() << " "
              << calib::client::JobStateName(done->state()) << ": " << done->error().message()
              << "\n";
    return 1;
  }

  // 5. Use the result: before/after on the held-out poses, and the calibrated model.
  const calib::v1::CalibrationResult& r = done->result();
  std::printf("held-out distance error: rms %.4f -> %.4f mm, max %.4f -> %.4f mm\n",
              r.stats().test_before().rms_mm(), r.stats().test_after().rms_mm(),
              r.stats().test_before().max_abs_mm(), r.stats().test_after().max_abs_mm());
  if (!model_out.empty()) {
    std::ofstream(model_out) << r.calibrated_model_text();
    std::cout << "calibrated model written to " << model_out << "\n";
  }
  return 0;
}
