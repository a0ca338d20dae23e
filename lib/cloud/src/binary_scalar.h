// Binary scalars of the PLY and PCD formats: their types and sizes, decoding one value of
// either byte order, and bulk decoding of x, y, z from fixed-size rows. Internal to
// calib::cloud.
#ifndef CALIB_CLOUD_SRC_BINARY_SCALAR_H_
#define CALIB_CLOUD_SRC_BINARY_SCALAR_H_

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace calib::cloud::internal {

inline constexpr bool kHostLittleEndian = std::endian::native == std::endian::little;

// The scalar types both formats can store (PLY's char..double, PCD's I/U/F of 1, 2, 4
// and F of 8 bytes).
enum class Scalar { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

// Bytes of one value: 1, 2, 4 or 8.
std::size_t ScalarSize(Scalar s);

// True for kFloat32 and kFloat64.
bool IsFloatScalar(Scalar s);

// The T stored at `p` (any alignment), its bytes reversed first when `swap`.
template <typename T>
T LoadAs(const char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

// The value of type `s` stored at `p`, as a double (exact: every type fits); `swap`
// reverses the bytes of multi-byte types first.
double LoadScalar(const char* p, Scalar s, bool swap);

// Where x, y, z sit in a fixed-size row: byte offsets from the row start and types.
struct XyzLayout {
  std::array<std::size_t, 3> offset{};
  std::array<Scalar, 3> type{Scalar::kFloat32, Scalar::kFloat32, Scalar::kFloat32};
};

// Appends `count` points read from rows `stride` bytes apart starting at `base` (the
// caller has checked that count * stride bytes are present). Rows of packed little-endian
// float x, y, z are copied with memcpy; anything else is decoded value by value.
void LoadXyzRows(const char* base, std::uint64_t count, std::size_t stride, const XyzLayout& layout,
                 bool swap, std::vector<Eigen::Vector3f>* out);

// True when `count` rows of `stride` bytes fit in `available` bytes (without overflow).
inline bool RowsFit(std::uint64_t count, std::size_t stride, std::size_t available) {
  return stride == 0 || count <= available / stride;
}

}  // namespace calib::cloud::internal

#endif  // CALIB_CLOUD_SRC_BINARY_SCALAR_H_
