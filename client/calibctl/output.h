// Output helpers of calibctl: aligned text tables, JSON -> YAML, a progress bar on stderr.
#ifndef CALIB_CLIENT_CALIBCTL_OUTPUT_H_
#define CALIB_CLIENT_CALIBCTL_OUTPUT_H_

#include <cstddef>
#include <iosfwd>
#include <string>
#include <vector>

#include "nlohmann/json.hpp"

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
