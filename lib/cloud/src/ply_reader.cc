// The PLY reader: ascii, binary_little_endian and binary_big_endian; x, y, z of the
// "vertex" element, every other property and element skipped. See format_reader.h.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "binary_scalar.h"
#include "calib/base/status_macros.h"
#include "format_reader.h"
#include "point_buffer.h"
#include "text_tokenizer.h"

namespace calib::cloud::internal {
namespace {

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
  // Bytes of a row of scalar properties.
  std::size_t FixedStride() const {
    std::size_t s = 0;
    for (const auto& p : properties) s += ScalarSize(p.type);
    return s;
  }
};

enum class PlyEncoding { kAscii, kBinaryLittle, kBinaryBig };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<PlyElement> elements;
  std::size_t vertex_index = 0;                 // the "vertex" element in `elements`
  std::array<int, 3> xyz_property{-1, -1, -1};  // x, y, z among its properties
  std::size_t body_offset = 0;

  const PlyElement& vertex() const { return elements[vertex_index]; }
  // For each property of element `e`: the axis it gives (0, 1, 2) or -1.
  std::vector<int> PropertyAxes(std::size_t e) const {
    std::vector<int> axes(elements[e].properties.size(), -1);
    if (e == vertex_index) {
      for (int a = 0; a < 3; ++a) axes[static_cast<std::size_t>(xyz_property[a])] = a;
    }
    return axes;
  }
};

// "property TYPE NAME" or "property list COUNT_TYPE TYPE NAME".
absl::Status ParseProperty(const std::vector<std::string_view>& w, const std::string& where,
                           PlyProperty* p) {
  if (w.size() == 5 && w[1] == "list") {
    p->is_list = true;
    if (!PlyScalarFromName(w[2], &p->count_type) || !PlyScalarFromName(w[3], &p->type)) {
      return Malformed("PLY", absl::StrCat(where, ": unknown list types"));
    }
    if (IsFloatScalar(p->count_type)) {
      return Malformed("PLY", absl::StrCat(where, ": a list count must be an integer type"));
    }
    p->name = std::string(w[4]);
    return absl::OkStatus();
  }
  if (w.size() == 3) {
    if (!PlyScalarFromName(w[1], &p->type)) {
      return Malformed("PLY", absl::StrCat(where, ": unknown property type ", Quote(w[1])));
    }
    p->name = std::string(w[2]);
    return absl::OkStatus();
  }
  return Malformed("PLY", absl::StrCat(where,
                                       ": expected 'property TYPE NAME' or "
                                       "'property list COUNT_TYPE TYPE NAME'"));
}

absl::Status ParseFormat(const std::vector<std::string_view>& w, const std::string& where,
                         PlyEncoding* encoding) {
  static constexpr std::pair<std::string_view, PlyEncoding> kFormats[] = {
      {"ascii", PlyEncoding::kAscii},
      {"binary_little_endian", PlyEncoding::kBinaryLittle},
      {"binary_big_endian", PlyEncoding::kBinaryBig}};
  if (w.size() < 2) return Malformed("PLY", absl::StrCat(where, ": missing format name"));
  for (const auto& [name, e] : kFormats) {
    if (w[1] == name) {
      *encoding = e;
      return absl::OkStatus();
    }
  }
  return Malformed("PLY", absl::StrCat(where, ": unknown format ", Quote(w[1]),
                                       " (ascii, binary_little_endian, binary_big_endian)"));
}

// The vertex element and the indices of its x, y, z properties.
absl::Status FindVertexXyz(PlyHeader* h) {
  const auto it = std::find_if(h->elements.begin(), h->elements.end(),
                               [](const PlyElement& e) { return e.name == "vertex"; });
  if (it == h->elements.end()) return Malformed("PLY", "no 'vertex' element in the header");
  h->vertex_index = static_cast<std::size_t>(it - h->elements.begin());
  for (std::size_t j = 0; j < it->properties.size(); ++j) {
    const PlyProperty& p = it->properties[j];
    const int a = AxisOfName(p.name);
    if (a < 0) continue;
    if (p.is_list) {
      return Malformed("PLY", absl::StrCat("vertex property '", p.name, "' is a list"));
    }
    h->xyz_property[a] = static_cast<int>(j);
  }
  for (int a = 0; a < 3; ++a) {
    if (h->xyz_property[a] < 0) {
      return Malformed("PLY",
                       absl::StrCat("the vertex element has no '", AxisName(a), "' property"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<PlyHeader> ParsePlyHeader(std::string_view bytes) {
  SplitText text;
  if (!SplitHeader(
          bytes, [](std::string_view l) { return Strip(l) == "end_header"; }, &text)) {
    return Malformed("PLY",
                     "no 'end_header' line; the header is incomplete or this is not a PLY file");
  }
  const std::vector<std::string_view>& lines = text.lines;
  if (lines.empty() || Strip(lines[0]) != "ply") {
    return Malformed("PLY", "the first line must be 'ply'");
  }
  PlyHeader h;
  h.body_offset = text.body_offset;
  bool have_format = false;
  for (std::size_t i = 1; i + 1 < lines.size(); ++i) {
    const std::vector<std::string_view> w = Words(lines[i]);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    const std::string where = HeaderLine(i, lines[i]);
    if (w[0] == "format") {
      RETURN_IF_ERROR(ParseFormat(w, where, &h.encoding));
      have_format = true;
    } else if (w[0] == "element") {
      PlyElement e;
      if (w.size() != 3 || !ParseUint64(w[2], &e.count)) {
        return Malformed("PLY", absl::StrCat(where, ": expected 'element NAME COUNT'"));
      }
      e.name = std::string(w[1]);
      h.elements.push_back(std::move(e));
    } else if (w[0] == "property") {
      if (h.elements.empty()) {
        return Malformed("PLY", absl::StrCat(where, ": property before any element"));
      }
      PlyProperty p;
      RETURN_IF_ERROR(ParseProperty(w, where, &p));
      h.elements.back().properties.push_back(std::move(p));
    } else {
      return Malformed("PLY", absl::StrCat(where, ": unknown keyword ", Quote(w[0])));
    }
  }
  if (!have_format) return Malformed("PLY", "no 'format' line in the header");
  RETURN_IF_ERROR(FindVertexXyz(&h));
  return h;
}

absl::Status Truncated(const PlyElement& e, std::uint64_t row) {
  return Malformed("PLY", absl::StrCat("truncated: ", e.name, " ", row, " of ", e.count));
}

// Ascii body: whitespace-separated values, rows of the elements in header order, up to
// and including the vertex element (what follows it is not read).
absl::Status ReadAsciiBody(const PlyHeader& h, std::string_view data,
                           std::vector<Eigen::Vector3f>* out) {
  Tokenizer tok(data);
  std::string_view t;
  for (std::size_t ei = 0; ei <= h.vertex_index; ++ei) {
    const PlyElement& e = h.elements[ei];
    const bool is_vertex = ei == h.vertex_index;
    if (e.properties.empty()) continue;  // empty rows (also guards a 2^64 row count)
    const std::vector<int> axes = h.PropertyAxes(ei);
    if (is_vertex) {
      // At most one point per 6 bytes ("0 0 0\n"): a lying count cannot over-allocate.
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
              return Malformed("PLY", absl::StrCat("truncated inside a list of ", e.name, " ", r));
            }
          }
          continue;
        }
        double value = 0;
        if (!ParseDouble(t, &value)) {
          return Malformed("PLY", absl::StrCat(e.name, " ", r, " property '", p.name,
                                               "': ", Quote(t), " is not a number"));
        }
        if (axes[j] >= 0) v[axes[j]] = static_cast<float>(value);
      }
      if (is_vertex) out->push_back(v);
    }
  }
  return absl::OkStatus();
}

// Binary rows of an element with list properties: walked value by value from `*pos`.
absl::Status WalkListRows(const PlyHeader& h, std::size_t ei, std::string_view data, bool swap,
                          std::size_t* pos, std::vector<Eigen::Vector3f>* out) {
  const PlyElement& e = h.elements[ei];
  const bool is_vertex = ei == h.vertex_index;
  const std::vector<int> axes = h.PropertyAxes(ei);
  for (std::uint64_t r = 0; r < e.count; ++r) {
    Eigen::Vector3f v = Eigen::Vector3f::Zero();
    for (std::size_t j = 0; j < e.properties.size(); ++j) {
      const PlyProperty& p = e.properties[j];
      const std::size_t remaining = data.size() - *pos;
      if (p.is_list) {
        const std::size_t cs = ScalarSize(p.count_type);
        if (remaining < cs) return Truncated(e, r);
        const double n = LoadScalar(data.data() + *pos, p.count_type, swap);
        *pos += cs;
        const std::size_t item = ScalarSize(p.type);
        if (n < 0 || n > static_cast<double>((data.size() - *pos) / item)) {
          return Malformed("PLY", absl::StrCat(e.name, " ", r, ": list of ", n,
                                               " items does not fit in the file"));
        }
        *pos += static_cast<std::size_t>(n) * item;
        continue;
      }
      const std::size_t sz = ScalarSize(p.type);
      if (remaining < sz) return Truncated(e, r);
      if (axes[j] >= 0)
        v[axes[j]] = static_cast<float>(LoadScalar(data.data() + *pos, p.type, swap));
      *pos += sz;
    }
    if (is_vertex) out->push_back(v);
  }
  return absl::OkStatus();
}

// Binary body: elements without lists are skipped (or, the vertices, decoded) in one step
// after a size check; elements with lists are walked row by row.
absl::Status ReadBinaryBody(const PlyHeader& h, std::string_view data,
                            std::vector<Eigen::Vector3f>* out) {
  const bool swap = (h.encoding == PlyEncoding::kBinaryBig) == kHostLittleEndian;
  std::size_t pos = 0;
  for (std::size_t ei = 0; ei <= h.vertex_index; ++ei) {
    const PlyElement& e = h.elements[ei];
    if (e.HasList()) {
      RETURN_IF_ERROR(WalkListRows(h, ei, data, swap, &pos, out));
      continue;
    }
    const std::size_t stride = e.FixedStride();
    const std::size_t remaining = data.size() - pos;
    if (!RowsFit(e.count, stride, remaining)) {
      return Malformed("PLY", absl::StrCat("truncated: the header declares ", e.count, " ", e.name,
                                           " rows of ", stride, " bytes (", e.count * stride,
                                           " bytes) but only ", remaining, " bytes follow"));
    }
    if (ei == h.vertex_index) {
      XyzLayout layout;
      for (int a = 0; a < 3; ++a) {
        for (int j = 0; j < h.xyz_property[a]; ++j)
          layout.offset[a] += ScalarSize(e.properties[j].type);
        layout.type[a] = e.properties[h.xyz_property[a]].type;
      }
      LoadXyzRows(data.data() + pos, e.count, stride, layout, swap, out);
    }
    pos += static_cast<std::size_t>(e.count) * stride;
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ParsePly(std::string_view bytes, const ValidationOptions& options,
                      std::vector<Eigen::Vector3f>* out) {
  ASSIGN_OR_RETURN(const PlyHeader header, ParsePlyHeader(bytes));
  RETURN_IF_ERROR(CheckDeclaredPoints(header.vertex().count, options));
  const std::string_view data = bytes.substr(header.body_offset);
  if (header.encoding == PlyEncoding::kAscii) return ReadAsciiBody(header, data, out);
  return ReadBinaryBody(header, data, out);
}

}  // namespace calib::cloud::internal
