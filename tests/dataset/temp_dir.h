// A GoogleTest fixture with a fresh per-test directory for dataset files.
#ifndef CALIB_TESTS_DATASET_TEMP_DIR_H_
#define CALIB_TESTS_DATASET_TEMP_DIR_H_

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "support/temp_dir.h"

namespace calib::testing {

class DatasetDirTest : public ::testing::Test {
 protected:
  // Writes `text` to dir_/name, creating directories.
  void Write(const std::string& name, const std::string& text) {
    std::filesystem::create_directories((dir_ / name).parent_path());
    std::ofstream(dir_ / name) << text;
  }
  // The content of dir_/name ("" when missing).
  std::string Read(const std::string& name) {
    std::ifstream in(dir_ / name);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

  TempDir temp_{"calib-dataset-test"};
  // The test's own directory, temp_'s path (removed after the test).
  std::filesystem::path dir_ = temp_.path();
};

}  // namespace calib::testing

#endif  // CALIB_TESTS_DATASET_TEMP_DIR_H_
