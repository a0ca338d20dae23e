// See binary_scalar.h.
#include "binary_scalar.h"

#include <iterator>

#include "point_buffer.h"

namespace calib::cloud::internal {

std::size_t ScalarSize(Scalar s) {
  // In the order of the enum.
  static constexpr std::size_t kSizes[] = {1, 1, 2, 2, 4, 4, 4, 8};
  static_assert(static_cast<std::size_t>(Scalar::kFloat64) + 1 == std::size(kSizes));
  return kSizes[static_cast<std::size_t>(s)];
}

bool IsFloatScalar(Scalar s) { return s == Scalar::kFloat32 || s == Scalar::kFloat64; }

double LoadScalar(const char* p, Scalar s, bool swap) {
  switch (s) {
    case Scalar::kInt8:
      return LoadAs<std::int8_t>(p, false);
    case Scalar::kUint8:
      return LoadAs<std::uint8_t>(p, false);
    case Scalar::kInt16:
      return LoadAs<std::int16_t>(p, swap);
    case Scalar::kUint16:
      return LoadAs<std::uint16_t>(p, swap);
    case Scalar::kInt32:
      return LoadAs<std::int32_t>(p, swap);
    case Scalar::kUint32:
      return LoadAs<std::uint32_t>(p, swap);
    case Scalar::kFloat32:
      return LoadAs<float>(p, swap);
    case Scalar::kFloat64:
      return LoadAs<double>(p, swap);
  }
  return 0.0;
}

void LoadXyzRows(const char* base, std::uint64_t count, std::size_t stride, const XyzLayout& layout,
                 bool swap, std::vector<Eigen::Vector3f>* out) {
  const std::size_t first = out->size();
  ReservePoints(out, static_cast<std::size_t>(count));
  out->resize(first + count);
  Eigen::Vector3f* dst = out->data() + first;
  const auto& offset = layout.offset;
  const auto& type = layout.type;
  const bool packed_floats = !swap && type[0] == Scalar::kFloat32 && type[1] == Scalar::kFloat32 &&
                             type[2] == Scalar::kFloat32 && offset[1] == offset[0] + 4 &&
                             offset[2] == offset[0] + 8;
  if (packed_floats && stride == 12 && offset[0] == 0) {
    std::memcpy(static_cast<void*>(dst), base, count * 12);
    return;
  }
  if (packed_floats) {
    for (std::uint64_t i = 0; i < count; ++i) {
      std::memcpy(static_cast<void*>(dst + i), base + i * stride + offset[0], 12);
    }
    return;
  }
  for (std::uint64_t i = 0; i < count; ++i) {
    const char* row = base + i * stride;
    for (int a = 0; a < 3; ++a) {
      dst[i][a] = static_cast<float>(LoadScalar(row + offset[a], type[a], swap));
    }
  }
}

}  // namespace calib::cloud::internal
