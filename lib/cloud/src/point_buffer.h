// Growing a point buffer for a reader. Internal to calib::cloud.
#ifndef CALIB_CLOUD_SRC_POINT_BUFFER_H_
#define CALIB_CLOUD_SRC_POINT_BUFFER_H_

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "calib/cloud/huge_pages.h"

namespace calib::cloud::internal {

// Reserves room for `n` more points in `*v`; when that allocates a new buffer, its
// untouched part is hinted for huge pages (see AdviseHugePages). Callers bound `n` by
// what the input can hold, so a lying header cannot make it allocate.
inline void ReservePoints(std::vector<Eigen::Vector3f>* v, std::size_t n) {
  const std::size_t want = v->size() + n;
  if (want <= v->capacity()) return;
  v->reserve(want);
  AdviseHugePages(v->data() + v->size(), (v->capacity() - v->size()) * sizeof(Eigen::Vector3f));
}

}  // namespace calib::cloud::internal

#endif  // CALIB_CLOUD_SRC_POINT_BUFFER_H_
