// The one per-test temporary directory of the tests (target calib_test_support).
#ifndef CALIB_TESTS_SUPPORT_TEMP_DIR_H_
#define CALIB_TESTS_SUPPORT_TEMP_DIR_H_

#include <stdlib.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace calib::testing {

// A fresh directory of its own, made by mkdtemp under the system temp dir as
// `<prefix>-XXXXXX`, removed with everything in it when the object goes out of scope:
// tests running in parallel, in this or another checkout, never share a path. A failing
// mkdtemp aborts the process (with a message on stderr): no test runs without its
// directory. Needs no GoogleTest, so the benchmarks use it too.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "calib-test") {
    std::string tmpl = (std::filesystem::temp_directory_path() / (prefix + "-XXXXXX")).string();
    if (::mkdtemp(tmpl.data()) == nullptr) {
      std::fprintf(stderr, "TempDir: mkdtemp(%s) failed\n", tmpl.c_str());
      std::abort();
    }
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  // The directory's absolute path.
  const std::string& path() const { return path_; }
  // The path of `name` inside the directory (not created).
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

}  // namespace calib::testing

#endif  // CALIB_TESTS_SUPPORT_TEMP_DIR_H_
