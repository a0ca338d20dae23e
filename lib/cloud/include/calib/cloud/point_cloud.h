// calib::cloud: the point-cloud value type shared by every library.
//
// A scan is a plain array of points in millimetres, in the scanner frame. Points are
// float (a scanner's native precision, and 12 bytes a point: a 1M-point scan is 12 MB);
// every estimate computed from them is done in double.
//
// Eigen::Vector3f is three contiguous floats with no padding or alignment requirement,
// so `points.data()` can be read as a packed little-endian float32 xyz buffer (the wire
// format of the upload RPC) on the platforms we build for.
#ifndef CALIB_CLOUD_POINT_CLOUD_H_
#define CALIB_CLOUD_POINT_CLOUD_H_

#include <Eigen/Core>
#include <vector>

namespace calib::cloud {

static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float),
              "Eigen::Vector3f must be three packed floats");

struct PointCloud {
  std::vector<Eigen::Vector3f> points;  // millimetres, scanner frame

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
};

}  // namespace calib::cloud

#endif  // CALIB_CLOUD_POINT_CLOUD_H_
