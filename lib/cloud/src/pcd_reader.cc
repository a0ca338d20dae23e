// The PCD reader (PCL's format, VERSION 0.7 headers): DATA ascii, binary and
// binary_compressed; x, y, z must be single floats, other fields are skipped. Our own
// reader, so that uploads parse from memory; the tests check it against files written by
// PCL. See format_reader.h.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "binary_scalar.h"
#include "calib/base/status_macros.h"
#include "format_reader.h"
#include "lzf.h"
#include "point_buffer.h"
#include "text_tokenizer.h"

namespace calib::cloud::internal {
namespace {

// PCD binary data is little-endian whatever the host.
constexpr bool kSwap = !kHostLittleEndian;

struct PcdField {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
  Scalar scalar = Scalar::kFloat32;  // meaningful for the TYPE/SIZE pairs we decode

  std::size_t bytes() const { return size * count; }
};

// The TYPE/SIZE pairs we can decode. I and U of SIZE 8 are accepted too, but only as
// fields to skip.
bool PcdScalar(char type, std::size_t size, Scalar* s) {
  struct Entry {
    char type;
    std::size_t size;
    Scalar scalar;
  };
  static constexpr Entry kPcdScalars[] = {{'F', 4, Scalar::kFloat32}, {'F', 8, Scalar::kFloat64},
                                          {'I', 1, Scalar::kInt8},    {'I', 2, Scalar::kInt16},
                                          {'I', 4, Scalar::kInt32},   {'U', 1, Scalar::kUint8},
                                          {'U', 2, Scalar::kUint16},  {'U', 4, Scalar::kUint32}};
  for (const Entry& e : kPcdScalars) {
    if (e.type == type && e.size == size) {
      *s = e.scalar;
      return true;
    }
  }
  return false;
}

constexpr std::size_t kMaxFieldCount = 1'000'000;  // COUNT above this: malformed

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t points = 0;
  std::string data_kind;
  std::size_t body_offset = 0;
  std::array<int, 3> xyz_field{-1, -1, -1};
  std::size_t stride = 0;  // bytes of one point (binary)

  // Byte offsets and types of x, y, z in a binary row.
  XyzLayout Layout() const {
    XyzLayout layout;
    for (int a = 0; a < 3; ++a) {
      for (int k = 0; k < xyz_field[a]; ++k) layout.offset[a] += fields[k].bytes();
      layout.type[a] = fields[xyz_field[a]].scalar;
    }
    return layout;
  }
};

// The raw header lines: FIELDS, SIZE, TYPE, COUNT as given, the counts parsed.
struct HeaderLines {
  std::vector<std::string_view> fields, sizes, types, counts;
  std::uint64_t width = 0, height = 1, points = 0;
  bool have_width = false, have_points = false;
  std::string data_kind;
};

absl::Status ParseKeywords(const std::vector<std::string_view>& lines, HeaderLines* h) {
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::vector<std::string_view> w = Words(lines[i]);
    if (w.empty() || w[0].front() == '#') continue;
    const std::string where = HeaderLine(i, lines[i]);
    const std::string_view key = w[0];
    auto count = [&](std::uint64_t* value, bool* seen) {
      if (w.size() != 2 || !ParseUint64(w[1], value)) return Malformed("PCD", where);
      if (seen != nullptr) *seen = true;
      return absl::OkStatus();
    };
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      h->fields.insert(h->fields.end(), w.begin() + 1, w.end());
    } else if (key == "SIZE") {
      h->sizes.assign(w.begin() + 1, w.end());
    } else if (key == "TYPE") {
      h->types.assign(w.begin() + 1, w.end());
    } else if (key == "COUNT") {
      h->counts.assign(w.begin() + 1, w.end());
    } else if (key == "WIDTH") {
      RETURN_IF_ERROR(count(&h->width, &h->have_width));
    } else if (key == "HEIGHT") {
      RETURN_IF_ERROR(count(&h->height, nullptr));
    } else if (key == "POINTS") {
      RETURN_IF_ERROR(count(&h->points, &h->have_points));
    } else if (key == "DATA") {
      if (w.size() != 2) return Malformed("PCD", absl::StrCat(where, ": expected 'DATA KIND'"));
      h->data_kind = std::string(w[1]);
    } else {
      return Malformed("PCD", absl::StrCat(where, ": unknown keyword ", Quote(key)));
    }
  }
  return absl::OkStatus();
}

// FIELDS, SIZE, TYPE, COUNT into fields; x, y, z located and checked.
absl::Status ParseFields(const HeaderLines& l, PcdHeader* h) {
  const std::size_t n = l.fields.size();
  if (n == 0) return Malformed("PCD", "no FIELDS line");
  if (l.sizes.size() != n || l.types.size() != n || (!l.counts.empty() && l.counts.size() != n)) {
    return Malformed(
        "PCD", absl::StrCat("FIELDS has ", n, " entries but SIZE has ", l.sizes.size(), ", TYPE ",
                            l.types.size(), " and COUNT ", l.counts.size()));
  }
  h->fields.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    PcdField& f = h->fields[k];
    f.name = std::string(l.fields[k]);
    std::uint64_t sz = 0, ct = 1;
    if (!ParseUint64(l.sizes[k], &sz) || l.types[k].size() != 1 ||
        (!l.counts.empty() && (!ParseUint64(l.counts[k], &ct) || ct == 0 || ct > kMaxFieldCount))) {
      return Malformed("PCD", absl::StrCat("bad SIZE/TYPE/COUNT for field '", f.name, "'"));
    }
    f.size = static_cast<std::size_t>(sz);
    f.type = l.types[k][0];
    f.count = static_cast<std::size_t>(ct);
    if (!PcdScalar(f.type, f.size, &f.scalar) &&
        !(f.size == 8 && (f.type == 'I' || f.type == 'U'))) {
      return Malformed("PCD", absl::StrCat("field '", f.name, "' has unsupported TYPE ",
                                           Quote(l.types[k]), " with SIZE ", f.size));
    }
    h->stride += f.bytes();
  }
  for (std::size_t k = 0; k < n; ++k) {
    const int a = AxisOfName(h->fields[k].name);
    if (a >= 0) h->xyz_field[a] = static_cast<int>(k);
  }
  for (int a = 0; a < 3; ++a) {
    const int k = h->xyz_field[a];
    if (k < 0) return Malformed("PCD", absl::StrCat("no '", AxisName(a), "' field"));
    if (h->fields[k].type != 'F' || h->fields[k].count != 1) {
      return Malformed("PCD", absl::StrCat("field '", h->fields[k].name,
                                           "' must be a single float (TYPE F, COUNT 1)"));
    }
  }
  return absl::OkStatus();
}

// POINTS from WIDTH, HEIGHT and POINTS, which must agree when all are given.
absl::Status ParsePointCount(const HeaderLines& l, PcdHeader* h) {
  if (!l.have_width && !l.have_points) return Malformed("PCD", "neither WIDTH nor POINTS given");
  if (l.have_width && l.height > 0 &&
      l.width > std::numeric_limits<std::uint64_t>::max() / l.height) {
    return Malformed("PCD", "WIDTH * HEIGHT overflows");
  }
  h->points = l.have_points ? l.points : l.width * l.height;
  if (l.have_width && l.have_points && l.width * l.height != l.points) {
    return Malformed("PCD", absl::StrCat("POINTS ", l.points, " != WIDTH * HEIGHT = ", l.width,
                                         " * ", l.height));
  }
  return absl::OkStatus();
}

absl::StatusOr<PcdHeader> ParsePcdHeader(std::string_view bytes) {
  SplitText text;
  auto is_data = [](std::string_view l) {
    const auto w = Words(l);
    return !w.empty() && w[0] == "DATA";
  };
  if (!SplitHeader(bytes, is_data, &text)) {
    return Malformed("PCD", "no 'DATA' line; the header is incomplete or this is not a PCD file");
  }
  HeaderLines lines;
  RETURN_IF_ERROR(ParseKeywords(text.lines, &lines));
  PcdHeader h;
  h.body_offset = text.body_offset;
  h.data_kind = lines.data_kind;
  RETURN_IF_ERROR(ParseFields(lines, &h));
  RETURN_IF_ERROR(ParsePointCount(lines, &h));
  return h;
}

// DATA ascii: one point per line, COUNT values per field.
absl::Status ReadAscii(const PcdHeader& h, std::string_view data,
                       std::vector<Eigen::Vector3f>* out) {
  std::size_t values_per_point = 0;
  std::array<std::size_t, 3> xyz_column{};
  for (std::size_t k = 0; k < h.fields.size(); ++k) {
    const int a = AxisOfName(h.fields[k].name);
    if (a >= 0 && static_cast<int>(k) == h.xyz_field[a]) xyz_column[a] = values_per_point;
    values_per_point += h.fields[k].count;
  }
  Tokenizer tok(data);
  std::string_view t;
  // At most one point per 6 bytes ("0 0 0\n"): a lying count cannot over-allocate.
  ReservePoints(out,
                static_cast<std::size_t>(std::min<std::uint64_t>(h.points, data.size() / 6 + 1)));
  for (std::uint64_t i = 0; i < h.points; ++i) {
    Eigen::Vector3f v;
    for (std::size_t c = 0; c < values_per_point; ++c) {
      if (!tok.Next(&t)) {
        return Malformed("PCD",
                         absl::StrCat("truncated: point ", i, " of ", h.points, " is incomplete"));
      }
      for (int a = 0; a < 3; ++a) {
        if (c != xyz_column[a]) continue;
        double value = 0;
        if (!ParseDouble(t, &value)) {
          return Malformed("PCD", absl::StrCat("point ", i, ": ", Quote(t), " is not a number"));
        }
        v[a] = static_cast<float>(value);
      }
    }
    out->push_back(v);
  }
  return absl::OkStatus();
}

// DATA binary: rows of `stride` bytes.
absl::Status ReadBinary(const PcdHeader& h, std::string_view data,
                        std::vector<Eigen::Vector3f>* out) {
  if (!RowsFit(h.points, h.stride, data.size())) {
    return Malformed("PCD", absl::StrCat("truncated: ", h.points, " points of ", h.stride,
                                         " bytes need ", h.points * h.stride, " bytes, only ",
                                         data.size(), " follow the header"));
  }
  LoadXyzRows(data.data(), h.points, h.stride, h.Layout(), kSwap, out);
  return absl::OkStatus();
}

// DATA binary_compressed: uint32 compressed and uncompressed sizes, then LZF data that
// decompresses to the fields column by column (all x, then all y, ...).
absl::Status ReadCompressed(const PcdHeader& h, std::string_view data,
                            std::vector<Eigen::Vector3f>* out) {
  if (data.size() < 8) return Malformed("PCD", "truncated: no compressed-size words");
  const std::uint32_t compressed = LoadAs<std::uint32_t>(data.data(), kSwap);
  const std::uint32_t uncompressed = LoadAs<std::uint32_t>(data.data() + 4, kSwap);
  if (compressed > data.size() - 8) {
    return Malformed("PCD", absl::StrCat("truncated: ", compressed, " compressed bytes declared, ",
                                         data.size() - 8, " present"));
  }
  if (!RowsFit(h.points, h.stride, std::numeric_limits<std::uint32_t>::max())) {
    return Malformed("PCD", "binary_compressed data larger than 4 GB");
  }
  if (uncompressed != h.points * h.stride) {
    return Malformed("PCD", absl::StrCat("uncompressed size ", uncompressed,
                                         " != POINTS * row size = ", h.points, " * ", h.stride));
  }
  if (h.points == 0) return absl::OkStatus();
  std::string raw(uncompressed, '\0');
  if (!LzfDecompress(reinterpret_cast<const unsigned char*>(data.data() + 8), compressed,
                     reinterpret_cast<unsigned char*>(raw.data()), raw.size())) {
    return Malformed("PCD", "corrupt LZF data in binary_compressed block");
  }
  // Column-major: field f's values for all points start at points * (offset of f).
  const XyzLayout layout = h.Layout();
  const std::size_t first = out->size();
  ReservePoints(out, static_cast<std::size_t>(h.points));
  out->resize(first + h.points);
  for (int a = 0; a < 3; ++a) {
    const char* column = raw.data() + static_cast<std::size_t>(h.points) * layout.offset[a];
    const std::size_t size = h.fields[h.xyz_field[a]].size;
    for (std::uint64_t i = 0; i < h.points; ++i) {
      (*out)[first + i][a] =
          static_cast<float>(LoadScalar(column + i * size, layout.type[a], kSwap));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ParsePcd(std::string_view bytes, const ValidationOptions& options,
                      std::vector<Eigen::Vector3f>* out) {
  ASSIGN_OR_RETURN(const PcdHeader header, ParsePcdHeader(bytes));
  RETURN_IF_ERROR(CheckDeclaredPoints(header.points, options));
  const std::string_view data = bytes.substr(header.body_offset);
  if (header.data_kind == "ascii") return ReadAscii(header, data, out);
  if (header.data_kind == "binary") return ReadBinary(header, data, out);
  if (header.data_kind == "binary_compressed") return ReadCompressed(header, data, out);
  return Malformed("PCD", absl::StrCat("unknown DATA kind ", Quote(header.data_kind),
                                       " (ascii, binary, binary_compressed)"));
}

}  // namespace calib::cloud::internal
