// Output helpers of calibctl: aligned text tables, protobuf messages as JSON, JSON -> YAML,
// a progress bar on stderr.
#ifndef CALIB_CLIENT_CALIBCTL_OUTPUT_H_
#define CALIB_CLIENT_CALIBCTL_OUTPUT_H_

#include <cstddef>
#include <iosfwd>
#include <string>
#include <vector>

#include "nlohmann/json.hpp"

namespace google::protobuf {
class Message;
}  // namespace google::protobuf

namespace calibctl {

// A text table: a header row and rows of cells, printed with columns padded to the
// widest cell. Numeric-looking cells are right-aligned.
class Table {
 public:
  explicit Table(std::vector<std::string> header) : header_(std::move(header)) {}
  void AddRow(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  void Print(std::ostream& out) const;
  bool empty() const { return rows_.empty(); }

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

// printf-style "%.*f".
std::string Fixed(double value, int digits);

// `message` in protobuf's JSON mapping (google::protobuf::util::MessageToJsonString): the
// proto field names (snake_case), every scalar field even when it has its default value,
// enums by name, 64-bit integers as strings. This is the one JSON schema of every calib.v1
// message calibctl prints.
nlohmann::json ProtoJson(const google::protobuf::Message& message);

// Prints `json` on stdout, indented by 2, with a newline.
void PrintJson(const nlohmann::json& json);

// Emits `json` as block-style YAML.
std::string JsonToYaml(const nlohmann::json& json);

// A one-line progress bar redrawn in place on stderr ("[#####     ] 12/64 label").
// Draws nothing when `enabled` is false (e.g. --quiet), and one line per update when
// stderr is not a terminal.
class ProgressBar {
 public:
  ProgressBar(std::size_t total, bool enabled);
  void Update(std::size_t done, const std::string& label);
  void Finish();

 private:
  std::size_t total_;
  bool enabled_;
  bool tty_;
  bool finished_ = false;
};

}  // namespace calibctl

#endif  // CALIB_CLIENT_CALIBCTL_OUTPUT_H_
