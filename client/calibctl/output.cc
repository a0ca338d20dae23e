#include "output.h"

#include <google/protobuf/message.h>
#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <ostream>

#include "yaml-cpp/yaml.h"

namespace calibctl {
namespace {

bool LooksNumeric(const std::string& s) {
  if (s.empty()) return false;
  std::size_t i = (s[0] == '-' || s[0] == '+') ? 1 : 0;
  if (i == s.size()) return false;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == 'e' || c == 'E' ||
          c == '-' || c == '+')) {
      return false;
    }
  }
  return true;
}

void EmitYaml(YAML::Emitter& out, const nlohmann::json& j) {
  switch (j.type()) {
    case nlohmann::json::value_t::object:
      out << YAML::BeginMap;
      for (auto it = j.begin(); it != j.end(); ++it) {
        out << YAML::Key << it.key() << YAML::Value;
        EmitYaml(out, it.value());
      }
      out << YAML::EndMap;
      break;
    case nlohmann::json::value_t::array: {
      // Short arrays of scalars (vectors, joint angles) read best inline.
      const bool scalars = j.size() <= 8 && std::all_of(j.begin(), j.end(), [](const auto& e) {
                             return e.is_primitive();
                           });
      if (scalars) out << YAML::Flow;
      out << YAML::BeginSeq;
      for (const auto& e : j) EmitYaml(out, e);
      out << YAML::EndSeq;
      break;
    }
    case nlohmann::json::value_t::string:
      out << j.get<std::string>();
      break;
    case nlohmann::json::value_t::boolean:
      out << j.get<bool>();
      break;
    case nlohmann::json::value_t::number_integer:
      out << j.get<long long>();
      break;
    case nlohmann::json::value_t::number_unsigned:
      out << j.get<unsigned long long>();
      break;
    case nlohmann::json::value_t::number_float:
      out << YAML::Precision(17) << j.get<double>();
      break;
    default:
      out << YAML::Null;
  }
}

}  // namespace

void Table::Print(std::ostream& out) const {
  std::vector<std::size_t> width(header_.size(), 0);
  for (std::size_t c = 0; c < header_.size(); ++c) width[c] = header_[c].size();
  for (const auto& row : rows_) {
    for (std::size_t c = 0; c < row.size() && c < width.size(); ++c) {
      width[c] = std::max(width[c], row[c].size());
    }
  }
  auto print_row = [&](const std::vector<std::string>& row, bool header) {
    static const std::string kEmpty;
    for (std::size_t c = 0; c < width.size(); ++c) {
      const std::string& cell = c < row.size() ? row[c] : kEmpty;
      const int w = static_cast<int>(width[c]);
      if (c > 0) out << "  ";
      if (!header && LooksNumeric(cell)) {
        out << std::right << std::setw(w) << cell;
      } else if (c + 1 < width.size()) {
        out << std::left << std::setw(w) << cell;
      } else {
        out << cell;
      }
    }
    out << std::right << '\n';
  };
  print_row(header_, true);
  for (const auto& row : rows_) print_row(row, false);
}

std::string Fixed(double value, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, value);
  return buf;
}

nlohmann::json ProtoJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.always_print_primitive_fields = true;
  std::string text;
  // MessageToJsonString fails only for messages with unresolvable Any fields (none here).
  (void)google::protobuf::util::MessageToJsonString(message, &text, options);
  return nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
}

void PrintJson(const nlohmann::json& json) { std::cout << json.dump(2) << "\n"; }

std::string JsonToYaml(const nlohmann::json& json) {
  YAML::Emitter out;
  EmitYaml(out, json);
  return std::string(out.c_str()) + "\n";
}

ProgressBar::ProgressBar(std::size_t total, bool enabled)
    : total_(total), enabled_(enabled), tty_(isatty(STDERR_FILENO) != 0) {}

void ProgressBar::Update(std::size_t done, const std::string& label) {
  if (!enabled_) return;
  constexpr int kWidth = 30;
  const double frac = total_ == 0 ? 1.0 : static_cast<double>(done) / static_cast<double>(total_);
  const int filled = std::clamp(static_cast<int>(frac * kWidth + 0.5), 0, kWidth);
  std::string bar(kWidth + 2, ' ');
  bar.front() = '[';
  bar.back() = ']';
  for (int i = 0; i < filled; ++i) bar[1 + i] = '#';
  if (tty_) {
    std::cerr << "\r\033[K" << bar << ' ' << done << '/' << total_ << ' ' << label << std::flush;
  } else {
    // Not a terminal (a log, CI): one line per 10 % step and the last one.
    const std::size_t step = std::max<std::size_t>(1, total_ / 10);
    if (done % step == 0 || done == total_) {
      std::cerr << bar << ' ' << done << '/' << total_ << ' ' << label << '\n';
    }
  }
}

void ProgressBar::Finish() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  if (tty_) std::cerr << '\n';
}

}  // namespace calibctl
