# calib::dataset: the dataset directory format (poses.csv, points.csv, scans/): reader,
# writer, and the per-pose capture sources calibctl uploads.
calib_add_library(dataset
  SOURCES src/csv.cc src/reader.cc src/writer.cc src/capture_sources.cc
  PUBLIC Eigen3::Eigen absl::status absl::statusor
  PRIVATE calib::base absl::strings absl::str_format)
