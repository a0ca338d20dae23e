// Private: the small CSV dialect of the dataset files (dataset.h) and value formatting.
#ifndef CALIB_DATASET_SRC_CSV_H_
#define CALIB_DATASET_SRC_CSV_H_

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace calib::dataset::internal {

// A CSV file: the header and the data rows, fields stripped of surrounding spaces.
struct Table {
  std::filesystem::path path;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  // 1-based line number of each row
};

// Reads `path`, skipping blank lines and '#' comments. NotFound when it cannot be opened;
// InvalidArgument for no header or a row whose field count differs from the header's.
absl::StatusOr<Table> ReadCsv(const std::filesystem::path& path);

// Checks that the header's columns from `first` on are q1[_deg] .. qN[_deg] and returns N.
absl::StatusOr<int> JointColumns(const Table& table, std::size_t first);

// The finite number in row `row`, column `column` (InvalidArgument naming file, line and
// column otherwise).
absl::StatusOr<double> Number(const Table& table, std::size_t row, std::size_t column);

// `count` numbers of row `row` starting at column `first`.
absl::StatusOr<std::vector<double>> Numbers(const Table& table, std::size_t row, std::size_t first,
                                            int count);

// 17 significant digits: parsing gives back the same double.
std::string FormatNumber(double value);

// ",q1_deg,...,qN_deg".
std::string JointHeader(int num_joints);

// Writes `text` to `path` (truncating). PermissionDenied / Internal on failure.
absl::Status WriteText(const std::filesystem::path& path, const std::string& text);

}  // namespace calib::dataset::internal

#endif  // CALIB_DATASET_SRC_CSV_H_
