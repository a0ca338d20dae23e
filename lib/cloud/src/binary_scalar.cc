// See binary_scalar.h.
#include "binary_scalar.h"

#include <iterator>

#include "point_buffer.h"

namespace calib::cloud::internal {

namespace {

template <typename T>
double Load(const char* p, bool swap) {
  return LoadAs<T>(p, swap && sizeof(T) > 1);
}

struct ScalarInfo {
  std::size_t size;
  double (*load)(const char*, bool);
};

template <typename T>
constexpr ScalarInfo InfoOf() {
  return {sizeof(T), &Load<T>};
}

// In the order of the enum.
constexpr ScalarInfo kScalars[] = {InfoOf<std::int8_t>(),  InfoOf<std::uint8_t>(),
                                   InfoOf<std::int16_t>(), InfoOf<std::uint16_t>(),
                                   InfoOf<std::int32_t>(), InfoOf<std::uint32_t>(),
                                   InfoOf<float>(),        InfoOf<double>()};
static_assert(static_cast<std::size_t>(Scalar::kFloat64) + 1 == std::size(kScalars));

const ScalarInfo& Info(Scalar s) { return kScalars[static_cast<std::size_t>(s)]; }

}  // namespace

std::size_t ScalarSize(Scalar s) { return Info(s).size; }

bool IsFloatScalar(Scalar s) { return s == Scalar::kFloat32 || s == Scalar::kFloat64; }

double LoadScalar(const char* p, Scalar s, bool swap) { return Info(s).load(p, swap); }

void LoadXyzRows(const char* base, std::uint64_t count, std::size_t stride, const XyzLayout& layout,
                 bool swap, std::vector<Eigen::Vector3f>* out) {
  // No rows: nothing to copy, and `out->data()` of an empty vector may be null (memcpy
  // from or to null is undefined even for 0 bytes).
  if (count == 0) return;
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
