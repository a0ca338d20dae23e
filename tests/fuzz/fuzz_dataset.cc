// Fuzz target: the dataset directory reader (calib/dataset/dataset.h, ReadCaptureSources
// over ReadDataset), the parser of the files a user hands to calibctl upload. The reader
// takes a directory, so each input is written as one: byte 0 holds flags (bit 0:
// prefer_points, bit 1: write poses.csv, bit 2: write points.csv), the rest up to the
// first NUL byte is poses.csv, what follows it points.csv. The directory (one per process,
// in $TMPDIR) also holds scans/a.ply, so scan paths can name a file that exists. Any status
// is fine; what reads must be consistent (one source per pose, a scan path or an apex).
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "calib/dataset/dataset.h"

namespace {

namespace fs = std::filesystem;

// The directory the inputs are written into; removed when the process exits normally.
class FuzzDir {
 public:
  FuzzDir() {
    std::string tmpl = (fs::temp_directory_path() / "calib-fuzz-dataset-XXXXXX").string();
    if (mkdtemp(tmpl.data()) == nullptr) std::abort();
    path_ = tmpl;
    fs::create_directories(path_ / "scans");
    std::ofstream(path_ / "scans" / "a.ply") << "ply\n";
  }
  ~FuzzDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

const fs::path& Dir() {
  static const FuzzDir dir;
  return dir.path();
}

void Put(const fs::path& path, bool present, std::string_view text) {
  std::error_code ec;
  fs::remove(path, ec);
  if (present) std::ofstream(path, std::ios::binary).write(text.data(), text.size());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned flags = data[0];
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::size_t nul = rest.find('\0');
  const std::string_view poses = rest.substr(0, nul);
  const std::string_view points =
      nul == std::string_view::npos ? std::string_view() : rest.substr(nul + 1);
  Put(Dir() / "poses.csv", (flags & 2) != 0, poses);
  Put(Dir() / "points.csv", (flags & 4) != 0, points);
  auto sources = calib::dataset::ReadCaptureSources(Dir().string(), (flags & 1) != 0);
  if (!sources.ok()) return 0;
  for (const auto& s : *sources) {
    if (s.pose_id < 0 || s.scan_path.empty() != s.apex_mm.has_value()) std::abort();
    if (s.apex_mm.has_value() && !s.apex_mm->allFinite()) std::abort();
    for (double q : s.joints_deg) {
      if (!std::isfinite(q)) std::abort();
    }
  }
  return 0;
}
