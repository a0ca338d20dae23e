// Scan file readers and writers. See scan_io.h.
//
// All parsing is done on an in-memory byte buffer with explicit bounds checks: a declared
// count is checked against the bytes present before anything is allocated or read, so a
// truncated or lying file is an error, never an out-of-bounds read. The PCD reader is our
// own (ascii, binary, binary_compressed with LZF), so that uploads can be parsed from memory;
// the tests check it against files written by PCL.
#include "calib/cloud/scan_io.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <memory>
#include <string_view>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/cloud/huge_pages.h"

namespace calib::cloud {
namespace {

constexpr bool kHostLittleEndian = std::endian::native == std::endian::little;

absl::Status Malformed(std::string_view what, std::string_view detail) {
  // (Debian's Abseil has its own string_view type: convert.)
  return absl::InvalidArgumentError(
      absl::StrCat("malformed ", std::string(what), " file: ", std::string(detail)));
}

// ---------------------------------------------------------------------------
// Small text helpers.

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

// Parses a whole token as a double (accepts a leading '+', "nan", "inf").
bool ParseDouble(std::string_view token, double* out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, *out);
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves *out unchanged on overflow; keep the sign, make it huge.
    *out = token.front() == '-' ? -std::numeric_limits<double>::infinity()
                                : std::numeric_limits<double>::infinity();
    return ptr == end;
  }
  return ec == std::errc() && ptr == end;
}

bool ParseUint64(std::string_view token, std::uint64_t* out) {
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  auto [ptr, ec] = std::from_chars(token.data(), end, *out);
  return ec == std::errc() && ptr == end;
}

std::string Quote(std::string_view s) {
  std::string t(s.substr(0, 40));
  for (char& c : t) {
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  }
  return absl::StrCat("'", t, s.size() > 40 ? "...'" : "'");
}

// Whitespace-separated tokens of a text body.
class Tokenizer {
 public:
  explicit Tokenizer(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {}
  bool Next(std::string_view* token) {
    while (p_ < end_ && IsSpace(*p_)) ++p_;
    if (p_ >= end_) return false;
    const char* b = p_;
    while (p_ < end_ && !IsSpace(*p_)) ++p_;
    *token = std::string_view(b, static_cast<std::size_t>(p_ - b));
    return true;
  }

 private:
  const char* p_;
  const char* end_;
};

// Splits the header (text lines up to and including the line for which `is_last` is true)
// from the body. Returns false when no such line exists.
template <typename Pred>
bool SplitHeader(std::string_view bytes, Pred is_last, std::vector<std::string_view>* lines,
                 std::size_t* body_offset) {
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    std::size_t nl = bytes.find('\n', pos);
    const bool has_nl = nl != std::string_view::npos;
    if (!has_nl) nl = bytes.size();
    std::string_view line = bytes.substr(pos, nl - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines->push_back(line);
    pos = has_nl ? nl + 1 : bytes.size();
    if (is_last(line)) {
      *body_offset = pos;
      return true;
    }
  }
  return false;
}

std::vector<std::string_view> Words(std::string_view line) {
  std::vector<std::string_view> words;
  Tokenizer tok(line);
  std::string_view w;
  while (tok.Next(&w)) words.push_back(w);
  return words;
}

std::string_view Strip(std::string_view s) {
  while (!s.empty() && IsSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsSpace(s.back())) s.remove_suffix(1);
  return s;
}

// ---------------------------------------------------------------------------
// Binary scalars.

enum class Scalar { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::size_t ScalarSize(Scalar s) {
  switch (s) {
    case Scalar::kInt8:
    case Scalar::kUint8:
      return 1;
    case Scalar::kInt16:
    case Scalar::kUint16:
      return 2;
    case Scalar::kInt32:
    case Scalar::kUint32:
    case Scalar::kFloat32:
      return 4;
    case Scalar::kFloat64:
      return 8;
  }
  return 1;
}

template <typename T>
T LoadAs(const char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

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

// Reserves room for `n` more points, hinting huge pages when the buffer is new.
void ReservePoints(std::vector<Eigen::Vector3f>* v, std::size_t n) {
  const std::size_t want = v->size() + n;
  if (want <= v->capacity()) return;
  v->reserve(want);
  AdviseHugePages(v->data() + v->size(), (v->capacity() - v->size()) * sizeof(Eigen::Vector3f));
}

// Reads `count` points with x, y, z at the given byte offsets of rows `stride` bytes apart.
void LoadXyzRows(const char* base, std::uint64_t count, std::size_t stride,
                 const std::size_t offset[3], const Scalar type[3], bool swap,
                 std::vector<Eigen::Vector3f>* out) {
  const std::size_t first = out->size();
  ReservePoints(out, static_cast<std::size_t>(count));
  out->resize(first + count);
  Eigen::Vector3f* dst = out->data() + first;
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

// ---------------------------------------------------------------------------
// PLY.

bool PlyScalarFromName(std::string_view name, Scalar* s) {
  static constexpr std::pair<std::string_view, Scalar> kNames[] = {
      {"char", Scalar::kInt8},      {"int8", Scalar::kInt8},       {"uchar", Scalar::kUint8},
      {"uint8", Scalar::kUint8},    {"short", Scalar::kInt16},     {"int16", Scalar::kInt16},
      {"ushort", Scalar::kUint16},  {"uint16", Scalar::kUint16},   {"int", Scalar::kInt32},
      {"int32", Scalar::kInt32},    {"uint", Scalar::kUint32},     {"uint32", Scalar::kUint32},
      {"float", Scalar::kFloat32},  {"float32", Scalar::kFloat32}, {"double", Scalar::kFloat64},
      {"float64", Scalar::kFloat64}};
  for (const auto& [n, t] : kNames) {
    if (n == name) {
      *s = t;
      return true;
    }
  }
  return false;
}

struct PlyProperty {
  std::string name;
  bool is_list = false;
  Scalar type = Scalar::kFloat32;      // item type for lists
  Scalar count_type = Scalar::kUint8;  // lists only
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  bool HasList() const {
    return std::any_of(properties.begin(), properties.end(),
                       [](const PlyProperty& p) { return p.is_list; });
  }
  std::size_t FixedStride() const {
    std::size_t s = 0;
    for (const auto& p : properties) s += ScalarSize(p.type);
    return s;
  }
};

enum class PlyEncoding { kAscii, kBinaryLittle, kBinaryBig };

absl::Status ParsePly(std::string_view bytes, const ValidationOptions& options,
                      std::vector<Eigen::Vector3f>* out) {
  std::vector<std::string_view> lines;
  std::size_t body = 0;
  if (!SplitHeader(
          bytes, [](std::string_view l) { return Strip(l) == "end_header"; }, &lines, &body)) {
    return Malformed("PLY",
                     "no 'end_header' line; the header is incomplete or this is not a PLY file");
  }
  if (lines.empty() || Strip(lines[0]) != "ply") {
    return Malformed("PLY", "the first line must be 'ply'");
  }
  bool have_format = false;
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<PlyElement> elements;
  for (std::size_t i = 1; i + 1 < lines.size(); ++i) {
    const std::vector<std::string_view> w = Words(lines[i]);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    const std::string where = absl::StrCat("header line ", i + 1, " ", Quote(lines[i]));
    if (w[0] == "format") {
      if (w.size() < 2) return Malformed("PLY", absl::StrCat(where, ": missing format name"));
      if (w[1] == "ascii") {
        encoding = PlyEncoding::kAscii;
      } else if (w[1] == "binary_little_endian") {
        encoding = PlyEncoding::kBinaryLittle;
      } else if (w[1] == "binary_big_endian") {
        encoding = PlyEncoding::kBinaryBig;
      } else {
        return Malformed("PLY", absl::StrCat(where, ": unknown format ", Quote(w[1]),
                                             " (ascii, binary_little_endian, binary_big_endian)"));
      }
      have_format = true;
    } else if (w[0] == "element") {
      PlyElement e;
      if (w.size() != 3 || !ParseUint64(w[2], &e.count)) {
        return Malformed("PLY", absl::StrCat(where, ": expected 'element NAME COUNT'"));
      }
      e.name = std::string(w[1]);
      elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (elements.empty()) {
        return Malformed("PLY", absl::StrCat(where, ": property before any element"));
      }
      PlyProperty p;
      if (w.size() == 5 && w[1] == "list") {
        p.is_list = true;
        if (!PlyScalarFromName(w[2], &p.count_type) || !PlyScalarFromName(w[3], &p.type)) {
          return Malformed("PLY", absl::StrCat(where, ": unknown list types"));
        }
        if (p.count_type == Scalar::kFloat32 || p.count_type == Scalar::kFloat64) {
          return Malformed("PLY", absl::StrCat(where, ": a list count must be an integer type"));
        }
        p.name = std::string(w[4]);
      } else if (w.size() == 3) {
        if (!PlyScalarFromName(w[1], &p.type)) {
          return Malformed("PLY", absl::StrCat(where, ": unknown property type ", Quote(w[1])));
        }
        p.name = std::string(w[2]);
      } else {
        return Malformed("PLY", absl::StrCat(where,
                                             ": expected 'property TYPE NAME' or "
                                             "'property list COUNT_TYPE TYPE NAME'"));
      }
      elements.back().properties.push_back(std::move(p));
    } else {
      return Malformed("PLY", absl::StrCat(where, ": unknown keyword ", Quote(w[0])));
    }
  }
  if (!have_format) return Malformed("PLY", "no 'format' line in the header");

  // The vertex element and its x, y, z.
  std::size_t vertex_index = elements.size();
  for (std::size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].name == "vertex") {
      vertex_index = i;
      break;
    }
  }
  if (vertex_index == elements.size()) {
    return Malformed("PLY", "no 'vertex' element in the header");
  }
  const PlyElement& vertex = elements[vertex_index];
  int xyz_prop[3] = {-1, -1, -1};
  for (std::size_t j = 0; j < vertex.properties.size(); ++j) {
    const PlyProperty& p = vertex.properties[j];
    for (int a = 0; a < 3; ++a) {
      if (p.name == std::string_view("xyz" + a, 1)) {
        if (p.is_list) {
          return Malformed("PLY", absl::StrCat("vertex property '", p.name, "' is a list"));
        }
        xyz_prop[a] = static_cast<int>(j);
      }
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (xyz_prop[a] < 0) {
      return Malformed("PLY", absl::StrCat("the vertex element has no '", std::string(1, "xyz"[a]),
                                           "' property"));
    }
  }
  if (vertex.count > options.max_points) {
    return absl::InvalidArgumentError(absl::StrCat(
        "scan declares ", vertex.count, " points, more than max_points = ", options.max_points));
  }

  const std::string_view data = bytes.substr(body);
  if (encoding == PlyEncoding::kAscii) {
    Tokenizer tok(data);
    std::string_view t;
    for (std::size_t ei = 0; ei <= vertex_index; ++ei) {
      const PlyElement& e = elements[ei];
      const bool is_vertex = ei == vertex_index;
      if (e.properties.empty()) continue;  // empty rows (also guards a 2^64 row count)
      if (is_vertex) {
        ReservePoints(
            out, static_cast<std::size_t>(std::min<std::uint64_t>(e.count, data.size() / 6 + 1)));
      }
      for (std::uint64_t r = 0; r < e.count; ++r) {
        Eigen::Vector3f v = Eigen::Vector3f::Zero();
        for (std::size_t j = 0; j < e.properties.size(); ++j) {
          const PlyProperty& p = e.properties[j];
          if (!tok.Next(&t)) {
            return Malformed("PLY", absl::StrCat("truncated: ", e.name, " ", r, " of ", e.count,
                                                 " is incomplete (the header declares more rows "
                                                 "than the file has)"));
          }
          if (p.is_list) {
            std::uint64_t n = 0;
            if (!ParseUint64(t, &n)) {
              return Malformed("PLY", absl::StrCat(e.name, " ", r, ": list count ", Quote(t),
                                                   " is not a non-negative integer"));
            }
            for (std::uint64_t k = 0; k < n; ++k) {
              if (!tok.Next(&t)) {
                return Malformed("PLY",
                                 absl::StrCat("truncated inside a list of ", e.name, " ", r));
              }
            }
            continue;
          }
          double value = 0;
          if (!ParseDouble(t, &value)) {
            return Malformed("PLY", absl::StrCat(e.name, " ", r, " property '", p.name,
                                                 "': ", Quote(t), " is not a number"));
          }
          if (is_vertex) {
            for (int a = 0; a < 3; ++a) {
              if (static_cast<int>(j) == xyz_prop[a]) v[a] = static_cast<float>(value);
            }
          }
        }
        if (is_vertex) out->push_back(v);
      }
    }
    return absl::OkStatus();
  }

  const bool swap = (encoding == PlyEncoding::kBinaryBig) == kHostLittleEndian;
  std::size_t pos = 0;
  for (std::size_t ei = 0; ei <= vertex_index; ++ei) {
    const PlyElement& e = elements[ei];
    const bool is_vertex = ei == vertex_index;
    if (!e.HasList()) {
      const std::size_t stride = e.FixedStride();
      const std::size_t remaining = data.size() - pos;
      if (stride > 0 && e.count > remaining / stride) {
        return Malformed("PLY",
                         absl::StrCat("truncated: the header declares ", e.count, " ", e.name,
                                      " rows of ", stride, " bytes (", e.count * stride,
                                      " bytes) but only ", remaining, " bytes follow"));
      }
      if (is_vertex) {
        std::size_t offset[3];
        Scalar type[3];
        for (int a = 0; a < 3; ++a) {
          std::size_t off = 0;
          for (int j = 0; j < xyz_prop[a]; ++j) off += ScalarSize(e.properties[j].type);
          offset[a] = off;
          type[a] = e.properties[xyz_prop[a]].type;
        }
        LoadXyzRows(data.data() + pos, e.count, stride, offset, type, swap, out);
      }
      pos += static_cast<std::size_t>(e.count) * stride;
      continue;
    }
    // Rows of varying length: walk them.
    for (std::uint64_t r = 0; r < e.count; ++r) {
      Eigen::Vector3f v = Eigen::Vector3f::Zero();
      for (std::size_t j = 0; j < e.properties.size(); ++j) {
        const PlyProperty& p = e.properties[j];
        const std::size_t remaining = data.size() - pos;
        if (p.is_list) {
          const std::size_t cs = ScalarSize(p.count_type);
          if (remaining < cs) {
            return Malformed("PLY", absl::StrCat("truncated: ", e.name, " ", r, " of ", e.count));
          }
          const double n = LoadScalar(data.data() + pos, p.count_type, swap);
          pos += cs;
          const std::size_t item = ScalarSize(p.type);
          if (n < 0 || n > static_cast<double>((data.size() - pos) / item)) {
            return Malformed("PLY", absl::StrCat(e.name, " ", r, ": list of ", n,
                                                 " items does not fit in the file"));
          }
          pos += static_cast<std::size_t>(n) * item;
          continue;
        }
        const std::size_t sz = ScalarSize(p.type);
        if (remaining < sz) {
          return Malformed("PLY", absl::StrCat("truncated: ", e.name, " ", r, " of ", e.count));
        }
        if (is_vertex) {
          for (int a = 0; a < 3; ++a) {
            if (static_cast<int>(j) == xyz_prop[a]) {
              v[a] = static_cast<float>(LoadScalar(data.data() + pos, p.type, swap));
            }
          }
        }
        pos += sz;
      }
      if (is_vertex) out->push_back(v);
    }
  }
  return absl::OkStatus();
}

// ---------------------------------------------------------------------------
// PCD.

// LZF decompression (the format of PCL's binary_compressed), bounds-checked.
bool LzfDecompress(const unsigned char* in, std::size_t in_len, unsigned char* out,
                   std::size_t out_len) {
  const unsigned char* ip = in;
  const unsigned char* const in_end = in + in_len;
  unsigned char* op = out;
  unsigned char* const out_end = out + out_len;
  while (ip < in_end) {
    std::size_t ctrl = *ip++;
    if (ctrl < 32) {  // literal run of ctrl + 1 bytes
      const std::size_t len = ctrl + 1;
      if (static_cast<std::size_t>(in_end - ip) < len ||
          static_cast<std::size_t>(out_end - op) < len) {
        return false;
      }
      std::memcpy(op, ip, len);
      op += len;
      ip += len;
    } else {  // back reference
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_end) return false;
        len += *ip++;
      }
      if (ip >= in_end) return false;
      const std::size_t back = ((ctrl & 0x1f) << 8) + *ip++ + 1;
      len += 2;
      if (back > static_cast<std::size_t>(op - out) ||
          static_cast<std::size_t>(out_end - op) < len) {
        return false;
      }
      const unsigned char* ref = op - back;
      for (std::size_t k = 0; k < len; ++k) *op++ = *ref++;  // may overlap
    }
  }
  return op == out_end;
}

struct PcdField {
  std::string name;
  std::size_t size = 4;
  char type = 'F';
  std::size_t count = 1;
};

bool PcdScalar(const PcdField& f, Scalar* s) {
  switch (f.type) {
    case 'F':
      if (f.size == 4)
        *s = Scalar::kFloat32;
      else if (f.size == 8)
        *s = Scalar::kFloat64;
      else
        return false;
      return true;
    case 'I':
      if (f.size == 1)
        *s = Scalar::kInt8;
      else if (f.size == 2)
        *s = Scalar::kInt16;
      else if (f.size == 4)
        *s = Scalar::kInt32;
      else
        return false;
      return true;
    case 'U':
      if (f.size == 1)
        *s = Scalar::kUint8;
      else if (f.size == 2)
        *s = Scalar::kUint16;
      else if (f.size == 4)
        *s = Scalar::kUint32;
      else
        return false;
      return true;
    default:
      return false;
  }
}

absl::Status ParsePcd(std::string_view bytes, const ValidationOptions& options,
                      std::vector<Eigen::Vector3f>* out) {
  std::vector<std::string_view> lines;
  std::size_t body = 0;
  auto is_data = [](std::string_view l) {
    const auto w = Words(l);
    return !w.empty() && w[0] == "DATA";
  };
  if (!SplitHeader(bytes, is_data, &lines, &body)) {
    return Malformed("PCD", "no 'DATA' line; the header is incomplete or this is not a PCD file");
  }
  std::vector<PcdField> fields;
  std::vector<std::string_view> sizes, types, counts;
  std::uint64_t width = 0, height = 1, points = 0;
  bool have_width = false, have_points = false;
  std::string data_kind;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::vector<std::string_view> w = Words(lines[i]);
    if (w.empty() || w[0].front() == '#') continue;
    const std::string where = absl::StrCat("header line ", i + 1, " ", Quote(lines[i]));
    const std::string_view key = w[0];
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      for (std::size_t k = 1; k < w.size(); ++k) fields.push_back({std::string(w[k]), 4, 'F', 1});
    } else if (key == "SIZE") {
      sizes.assign(w.begin() + 1, w.end());
    } else if (key == "TYPE") {
      types.assign(w.begin() + 1, w.end());
    } else if (key == "COUNT") {
      counts.assign(w.begin() + 1, w.end());
    } else if (key == "WIDTH") {
      if (w.size() != 2 || !ParseUint64(w[1], &width)) return Malformed("PCD", where);
      have_width = true;
    } else if (key == "HEIGHT") {
      if (w.size() != 2 || !ParseUint64(w[1], &height)) return Malformed("PCD", where);
    } else if (key == "POINTS") {
      if (w.size() != 2 || !ParseUint64(w[1], &points)) return Malformed("PCD", where);
      have_points = true;
    } else if (key == "DATA") {
      if (w.size() != 2) return Malformed("PCD", absl::StrCat(where, ": expected 'DATA KIND'"));
      data_kind = std::string(w[1]);
    } else {
      return Malformed("PCD", absl::StrCat(where, ": unknown keyword ", Quote(key)));
    }
  }
  if (fields.empty()) return Malformed("PCD", "no FIELDS line");
  if (sizes.size() != fields.size() || types.size() != fields.size() ||
      (!counts.empty() && counts.size() != fields.size())) {
    return Malformed(
        "PCD", absl::StrCat("FIELDS has ", fields.size(), " entries but SIZE has ", sizes.size(),
                            ", TYPE ", types.size(), " and COUNT ", counts.size()));
  }
  std::size_t stride = 0;
  std::vector<Scalar> scalar(fields.size());
  for (std::size_t k = 0; k < fields.size(); ++k) {
    PcdField& f = fields[k];
    std::uint64_t sz = 0, ct = 1;
    if (!ParseUint64(sizes[k], &sz) || types[k].size() != 1 ||
        (!counts.empty() && (!ParseUint64(counts[k], &ct) || ct == 0 || ct > 1'000'000))) {
      return Malformed("PCD", absl::StrCat("bad SIZE/TYPE/COUNT for field '", f.name, "'"));
    }
    f.size = static_cast<std::size_t>(sz);
    f.type = types[k][0];
    f.count = static_cast<std::size_t>(ct);
    if (!PcdScalar(f, &scalar[k]) && !(f.size == 8 && (f.type == 'I' || f.type == 'U'))) {
      return Malformed("PCD", absl::StrCat("field '", f.name, "' has unsupported TYPE ",
                                           Quote(types[k]), " with SIZE ", f.size));
    }
    stride += f.size * f.count;
  }
  int xyz_field[3] = {-1, -1, -1};
  for (std::size_t k = 0; k < fields.size(); ++k) {
    for (int a = 0; a < 3; ++a) {
      if (fields[k].name == std::string_view("xyz" + a, 1)) xyz_field[a] = static_cast<int>(k);
    }
  }
  for (int a = 0; a < 3; ++a) {
    const int k = xyz_field[a];
    if (k < 0) {
      return Malformed("PCD", absl::StrCat("no '", std::string(1, "xyz"[a]), "' field"));
    }
    if (fields[k].type != 'F' || fields[k].count != 1) {
      return Malformed("PCD", absl::StrCat("field '", fields[k].name,
                                           "' must be a single float (TYPE F, COUNT 1)"));
    }
  }
  if (!have_width && !have_points) return Malformed("PCD", "neither WIDTH nor POINTS given");
  if (have_width && height > 0 && width > std::numeric_limits<std::uint64_t>::max() / height) {
    return Malformed("PCD", "WIDTH * HEIGHT overflows");
  }
  if (!have_points) points = width * height;
  if (have_width && have_points && width * height != points) {
    return Malformed(
        "PCD", absl::StrCat("POINTS ", points, " != WIDTH * HEIGHT = ", width, " * ", height));
  }
  if (points > options.max_points) {
    return absl::InvalidArgumentError(absl::StrCat(
        "scan declares ", points, " points, more than max_points = ", options.max_points));
  }

  const std::string_view data = bytes.substr(body);
  if (data_kind == "ascii") {
    std::size_t values_per_point = 0;
    std::size_t xyz_col[3] = {0, 0, 0};
    for (std::size_t k = 0; k < fields.size(); ++k) {
      for (int a = 0; a < 3; ++a) {
        if (static_cast<int>(k) == xyz_field[a]) xyz_col[a] = values_per_point;
      }
      values_per_point += fields[k].count;
    }
    Tokenizer tok(data);
    std::string_view t;
    ReservePoints(out,
                  static_cast<std::size_t>(std::min<std::uint64_t>(points, data.size() / 6 + 1)));
    for (std::uint64_t i = 0; i < points; ++i) {
      Eigen::Vector3f v;
      for (std::size_t c = 0; c < values_per_point; ++c) {
        if (!tok.Next(&t)) {
          return Malformed("PCD",
                           absl::StrCat("truncated: point ", i, " of ", points, " is incomplete"));
        }
        for (int a = 0; a < 3; ++a) {
          if (c == xyz_col[a]) {
            double value = 0;
            if (!ParseDouble(t, &value)) {
              return Malformed("PCD",
                               absl::StrCat("point ", i, ": ", Quote(t), " is not a number"));
            }
            v[a] = static_cast<float>(value);
          }
        }
      }
      out->push_back(v);
    }
    return absl::OkStatus();
  }
  std::size_t field_offset[3];
  Scalar type[3];
  for (int a = 0; a < 3; ++a) {
    std::size_t off = 0;
    for (int k = 0; k < xyz_field[a]; ++k) off += fields[k].size * fields[k].count;
    field_offset[a] = off;
    type[a] = scalar[xyz_field[a]];
  }
  const bool swap = !kHostLittleEndian;  // PCD binary data is little-endian
  if (data_kind == "binary") {
    if (stride > 0 && points > data.size() / stride) {
      return Malformed(
          "PCD", absl::StrCat("truncated: ", points, " points of ", stride, " bytes need ",
                              points * stride, " bytes, only ", data.size(), " follow the header"));
    }
    LoadXyzRows(data.data(), points, stride, field_offset, type, swap, out);
    return absl::OkStatus();
  }
  if (data_kind == "binary_compressed") {
    if (data.size() < 8) return Malformed("PCD", "truncated: no compressed-size words");
    const std::uint32_t compressed = LoadAs<std::uint32_t>(data.data(), swap);
    const std::uint32_t uncompressed = LoadAs<std::uint32_t>(data.data() + 4, swap);
    if (compressed > data.size() - 8) {
      return Malformed("PCD",
                       absl::StrCat("truncated: ", compressed, " compressed bytes declared, ",
                                    data.size() - 8, " present"));
    }
    if (stride > 0 && points > std::numeric_limits<std::uint32_t>::max() / stride) {
      return Malformed("PCD", "binary_compressed data larger than 4 GB");
    }
    if (uncompressed != points * stride) {
      return Malformed("PCD", absl::StrCat("uncompressed size ", uncompressed,
                                           " != POINTS * row size = ", points, " * ", stride));
    }
    if (points == 0) return absl::OkStatus();
    std::string raw(uncompressed, '\0');
    if (!LzfDecompress(reinterpret_cast<const unsigned char*>(data.data() + 8), compressed,
                       reinterpret_cast<unsigned char*>(raw.data()), raw.size())) {
      return Malformed("PCD", "corrupt LZF data in binary_compressed block");
    }
    // Column-major: each field's values for all points, one field after the other.
    const std::size_t first = out->size();
    ReservePoints(out, static_cast<std::size_t>(points));
    out->resize(first + points);
    for (int a = 0; a < 3; ++a) {
      const std::size_t base = static_cast<std::size_t>(points) * field_offset[a];
      const std::size_t sz = fields[xyz_field[a]].size;
      for (std::uint64_t i = 0; i < points; ++i) {
        (*out)[first + i][a] =
            static_cast<float>(LoadScalar(raw.data() + base + i * sz, type[a], swap));
      }
    }
    return absl::OkStatus();
  }
  return Malformed("PCD", absl::StrCat("unknown DATA kind ", Quote(data_kind),
                                       " (ascii, binary, binary_compressed)"));
}

// ---------------------------------------------------------------------------
// XYZ text.

absl::Status ParseXyz(std::string_view bytes, const ValidationOptions& options,
                      std::vector<Eigen::Vector3f>* out) {
  ReservePoints(out, std::min<std::size_t>(bytes.size() / 12 + 1, options.max_points));
  std::size_t pos = 0;
  std::size_t line_no = 0;
  while (pos < bytes.size()) {
    std::size_t nl = bytes.find('\n', pos);
    if (nl == std::string_view::npos) nl = bytes.size();
    std::string_view line = bytes.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    const std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    // Columns separated by spaces, tabs, commas or semicolons.
    const char* p = line.data();
    const char* end = line.data() + line.size();
    auto is_sep = [](char c) { return IsSpace(c) || c == ',' || c == ';'; };
    double v[3];
    int n = 0;
    while (n < 3) {
      while (p < end && is_sep(*p)) ++p;
      if (p >= end) break;
      const char* b = p;
      while (p < end && !is_sep(*p)) ++p;
      const std::string_view tok(b, static_cast<std::size_t>(p - b));
      if (!ParseDouble(tok, &v[n])) {
        return Malformed("XYZ",
                         absl::StrCat("line ", line_no, ": ", Quote(tok),
                                      " is not a number (comment header lines out with '#')"));
      }
      ++n;
    }
    if (n == 0) continue;  // blank or comment
    if (n < 3) {
      return Malformed("XYZ", absl::StrCat("line ", line_no, " has ", n,
                                           " number(s), expected at least 3 (x y z)"));
    }
    if (out->size() >= options.max_points) {
      return absl::InvalidArgumentError(
          absl::StrCat("scan has more than max_points = ", options.max_points, " points"));
    }
    out->emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
  }
  return absl::OkStatus();
}

ScanFormat SniffFormat(std::string_view bytes) {
  if (bytes.starts_with("ply\n") || bytes.starts_with("ply\r\n")) return ScanFormat::kPly;
  // PCD files start with a '# .PCD' comment or the VERSION line.
  std::size_t p = 0;
  while (p < bytes.size() && IsSpace(bytes[p])) ++p;
  const std::string_view rest = bytes.substr(p);
  if (rest.starts_with("# .PCD") || rest.starts_with("VERSION") || rest.starts_with("FIELDS")) {
    return ScanFormat::kPcd;
  }
  return ScanFormat::kXyz;
}

// File writing with errors checked at every step.
class OutFile {
 public:
  explicit OutFile(const std::string& path)
      : path_(path), f_(std::fopen(path.c_str(), "wb")), open_errno_(f_ == nullptr ? errno : 0) {}
  ~OutFile() {
    if (f_ != nullptr) std::fclose(f_);
  }
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;
  bool ok() const { return f_ != nullptr && ok_; }
  void Write(const void* data, std::size_t n) {
    if (ok() && n > 0 && std::fwrite(data, 1, n, f_) != n) ok_ = false;
  }
  void Write(std::string_view s) { Write(s.data(), s.size()); }
  absl::Status Close() {
    if (f_ == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("cannot write ", path_, ": ", std::strerror(open_errno_)));
    }
    const int rc = std::fclose(f_);
    f_ = nullptr;
    if (!ok_ || rc != 0) {
      return absl::InternalError(
          absl::StrCat("error writing ", path_, " (disk full or I/O error)"));
    }
    return absl::OkStatus();
  }

 private:
  std::string path_;
  std::FILE* f_;
  int open_errno_;
  bool ok_ = true;
};

void AppendFloat(float v, std::string* s) {
  char buf[32];
  auto [ptr, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  if (ec != std::errc()) {
    s->append("nan");
    return;
  }
  s->append(buf, ptr);
}

std::string XyzLines(const PointCloud& cloud, std::size_t begin, std::size_t end) {
  std::string s;
  s.reserve((end - begin) * 30);
  for (std::size_t i = begin; i < end; ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    AppendFloat(p.x(), &s);
    s.push_back(' ');
    AppendFloat(p.y(), &s);
    s.push_back(' ');
    AppendFloat(p.z(), &s);
    s.push_back('\n');
  }
  return s;
}

absl::Status WriteText(OutFile& f, const PointCloud& cloud) {
  constexpr std::size_t kChunk = 1 << 16;
  for (std::size_t b = 0; b < cloud.size(); b += kChunk) {
    f.Write(XyzLines(cloud, b, std::min(cloud.size(), b + kChunk)));
  }
  return f.Close();
}

}  // namespace

// ---------------------------------------------------------------------------
// Public API.

const char* ScanFormatName(ScanFormat format) {
  switch (format) {
    case ScanFormat::kPly:
      return "ply";
    case ScanFormat::kPcd:
      return "pcd";
    case ScanFormat::kXyz:
      return "xyz";
    case ScanFormat::kUnknown:
      break;
  }
  return "unknown";
}

ScanFormat ScanFormatFromName(const std::string& name) {
  const std::string n = absl::AsciiStrToLower(name);
  if (n == "ply") return ScanFormat::kPly;
  if (n == "pcd") return ScanFormat::kPcd;
  if (n == "xyz" || n == "txt") return ScanFormat::kXyz;
  return ScanFormat::kUnknown;
}

ScanFormat ScanFormatFromPath(const std::string& path) {
  const std::string ext = absl::AsciiStrToLower(std::filesystem::path(path).extension().string());
  if (ext == ".ply") return ScanFormat::kPly;
  if (ext == ".pcd") return ScanFormat::kPcd;
  if (ext == ".xyz" || ext == ".txt" || ext == ".asc") return ScanFormat::kXyz;
  return ScanFormat::kUnknown;
}

absl::Status ValidationOptions::Validate() const {
  if (max_points == 0) {
    return absl::InvalidArgumentError("ValidationOptions.max_points must be at least 1");
  }
  if (min_points > max_points) {
    return absl::InvalidArgumentError(absl::StrCat("ValidationOptions.min_points (", min_points,
                                                   ") exceeds max_points (", max_points, ")"));
  }
  if (!(max_abs_coordinate_mm > 0) || std::isnan(max_abs_coordinate_mm)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "ValidationOptions.max_abs_coordinate_mm must be > 0, got ", max_abs_coordinate_mm));
  }
  return absl::OkStatus();
}

absl::Status ValidateCloud(PointCloud& cloud, const ValidationOptions& options,
                           CloudReport* report) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  CloudReport r;
  if (report != nullptr) r.format = report->format;
  r.points_in = cloud.size();
  std::vector<Eigen::Vector3f>& pts = cloud.points;
  const float limit = static_cast<float>(
      std::min<double>(options.max_abs_coordinate_mm, std::numeric_limits<float>::max()));
  std::size_t kept = 0;
  std::size_t bad_index = pts.size();
  float bad_value = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3f p = pts[i];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.z())) continue;
    const float m = p.cwiseAbs().maxCoeff();
    if (m > limit && bad_index == pts.size()) {
      bad_index = i;
      bad_value = m;
    }
    pts[kept++] = p;
  }
  pts.resize(kept);
  r.non_finite_dropped = r.points_in - kept;
  r.points_kept = kept;
  if (report != nullptr) *report = r;
  if (r.points_in == 0) return absl::InvalidArgumentError("scan is empty");
  if (kept < options.min_points) {
    return absl::InvalidArgumentError(
        absl::StrCat("scan has ", kept, " finite points (", r.non_finite_dropped,
                     " NaN/Inf dropped), at least ", options.min_points, " needed"));
  }
  if (kept > options.max_points) {
    return absl::InvalidArgumentError(absl::StrCat("scan has ", kept, " points, more than the ",
                                                   options.max_points, " allowed (max_points)"));
  }
  if (bad_index != r.points_in) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "point %d has |coordinate| %.3g mm > %g mm; the scan must be in millimetres, centred "
        "near the scanner (raise max_abs_coordinate_mm if this is intended)",
        bad_index, bad_value, options.max_abs_coordinate_mm));
  }
  return absl::OkStatus();
}

absl::StatusOr<PointCloud> CloudFromPackedXyz(const float* xyz, std::size_t count,
                                              const ValidationOptions& options,
                                              CloudReport* report) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (count > 0 && xyz == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("CloudFromPackedXyz: null buffer for ", count, " points"));
  }
  if (count > options.max_points) {
    return absl::InvalidArgumentError(absl::StrCat("scan has ", count, " points, more than the ",
                                                   options.max_points, " allowed (max_points)"));
  }
  PointCloud cloud;
  ReservePoints(&cloud.points, count);
  cloud.points.resize(count);
  if (count > 0) std::memcpy(static_cast<void*>(cloud.points.data()), xyz, count * 12);
  if (absl::Status s = ValidateCloud(cloud, options, report); !s.ok()) return s;
  return cloud;
}

namespace {

absl::StatusOr<PointCloud> ParseView(std::string_view bytes, ScanFormat format,
                                     const ValidationOptions& options, CloudReport* report) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (format == ScanFormat::kUnknown) format = SniffFormat(bytes);
  PointCloud cloud;
  absl::Status parsed;
  switch (format) {
    case ScanFormat::kPly:
      parsed = ParsePly(bytes, options, &cloud.points);
      break;
    case ScanFormat::kPcd:
      parsed = ParsePcd(bytes, options, &cloud.points);
      break;
    case ScanFormat::kXyz:
      parsed = ParseXyz(bytes, options, &cloud.points);
      break;
    case ScanFormat::kUnknown:
      break;
  }
  if (!parsed.ok()) return parsed;
  CloudReport r;
  r.format = format;
  absl::Status valid = ValidateCloud(cloud, options, &r);
  if (report != nullptr) *report = r;
  if (!valid.ok()) return valid;
  return cloud;
}

// The bytes of a whole file. A regular file is read with read(2) into an anonymous
// mapping backed by huge pages where the kernel allows (see AdviseHugePages). The file itself is
// not mapped on purpose: a file truncated while mapped would raise SIGBUS instead of an error.
// Other files (pipes, devices) are read into a string.
class FileBytes {
 public:
  FileBytes() = default;
  FileBytes(const FileBytes&) = delete;
  FileBytes& operator=(const FileBytes&) = delete;
  ~FileBytes() {
    if (map_ != nullptr) ::munmap(map_, capacity_);
  }

  absl::Status Open(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(path, ": cannot open: ", std::strerror(errno)));
    }
    absl::Status status = Read(fd, path);
    ::close(fd);
    return status;
  }

  std::string_view view() const {
    if (map_ != nullptr) return std::string_view(static_cast<const char*>(map_), size_);
    return copy_;
  }

 private:
  absl::Status Read(int fd, const std::string& path) {
    struct stat st {};
    if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0) {
      capacity_ = static_cast<std::size_t>(st.st_size) + 1;  // +1: a growing file shows
      void* m =
          ::mmap(nullptr, capacity_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (m != MAP_FAILED) {
        map_ = m;
        AdviseHugePages(map_, capacity_);
        char* buf = static_cast<char*>(map_);
        while (size_ < capacity_) {
          const ssize_t n = ::read(fd, buf + size_, capacity_ - size_);
          if (n == 0) break;
          if (n < 0) {
            if (errno == EINTR) continue;
            return absl::InvalidArgumentError(
                absl::StrCat(path, ": read error: ", std::strerror(errno)));
          }
          size_ += static_cast<std::size_t>(n);
        }
        if (size_ == capacity_) {
          return absl::InvalidArgumentError(
              absl::StrCat(path,
                           ": the file grew while being read; read it again when the "
                           "writer has finished"));
        }
        return absl::OkStatus();
      }
      capacity_ = 0;
    }
    char buf[1 << 16];
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof(buf));
      if (n == 0) break;
      if (n < 0) {
        if (errno == EINTR) continue;
        return absl::InvalidArgumentError(
            absl::StrCat(path, ": read error: ", std::strerror(errno)));
      }
      copy_.append(buf, static_cast<std::size_t>(n));
    }
    return absl::OkStatus();
  }

  void* map_ = nullptr;
  std::size_t capacity_ = 0;
  std::size_t size_ = 0;
  std::string copy_;
};

}  // namespace

absl::StatusOr<PointCloud> ParseScan(const std::string& bytes, ScanFormat format,
                                     const ValidationOptions& options, CloudReport* report) {
  return ParseView(bytes, format, options, report);
}

absl::StatusOr<PointCloud> ReadScan(const std::string& path, const ValidationOptions& options,
                                    CloudReport* report, ScanFormat format) {
  if (format == ScanFormat::kUnknown) format = ScanFormatFromPath(path);
  if (format == ScanFormat::kUnknown) {
    return absl::InvalidArgumentError(
        absl::StrCat(path,
                     ": unknown scan format; use a .ply, .pcd, .xyz, .txt or .asc file or name the "
                     "format"));
  }
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return absl::NotFoundError(absl::StrCat(path, ": no such file"));
  }
  if (std::filesystem::is_directory(path, ec)) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": is a directory, not a scan file"));
  }
  FileBytes file;
  if (absl::Status s = file.Open(path); !s.ok()) return s;
  absl::StatusOr<PointCloud> cloud = ParseView(file.view(), format, options, report);
  if (!cloud.ok()) {
    return absl::Status(cloud.status().code(), absl::StrCat(path, ": ", cloud.status().message()));
  }
  return cloud;
}

absl::Status WritePly(const std::string& path, const PointCloud& cloud, bool binary) {
  OutFile f(path);
  f.Write(absl::StrCat("ply\nformat ", binary ? "binary_little_endian" : "ascii",
                       " 1.0\ncomment calib scan, millimetres\nelement vertex ", cloud.size(),
                       "\nproperty float x\nproperty float y\nproperty float z\nend_header\n"));
  if (!binary) return WriteText(f, cloud);
  if (kHostLittleEndian) {
    f.Write(cloud.points.data(), cloud.size() * 12);
  } else {
    std::vector<unsigned char> le(cloud.size() * 12);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        unsigned char b[4];
        std::memcpy(b, &cloud.points[i][a], 4);
        std::reverse(b, b + 4);
        std::memcpy(&le[i * 12 + a * 4], b, 4);
      }
    }
    f.Write(le.data(), le.size());
  }
  return f.Close();
}

absl::Status WriteXyz(const std::string& path, const PointCloud& cloud) {
  OutFile f(path);
  return WriteText(f, cloud);
}

}  // namespace calib::cloud
