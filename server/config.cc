#include "server/config.h"

#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace calib::server {
namespace {

const char* const kLogLevels[] = {"trace", "debug", "info", "warn", "error", "off"};

template <typename T>
absl::Status ReadScalar(const YAML::Node& node, const std::string& key, const std::string& origin,
                        T& out) {
  try {
    out = node.as<T>();
    return absl::OkStatus();
  } catch (const std::exception&) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s: key '%s' (line %d) has an invalid value '%s'", origin, key,
                        node.Mark().line + 1, node.IsScalar() ? node.Scalar() : "<non-scalar>"));
  }
}

// Environment value -> field, with a clear error naming the variable.
absl::Status EnvInt(const EnvLookup& env, const char* name, int& out) {
  std::optional<std::string> v = env(name);
  if (!v.has_value() || v->empty()) return absl::OkStatus();
  if (!absl::SimpleAtoi(*v, &out)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("environment %s='%s' is not an integer", name, *v));
  }
  return absl::OkStatus();
}

absl::Status EnvInt64(const EnvLookup& env, const char* name, int64_t& out) {
  std::optional<std::string> v = env(name);
  if (!v.has_value() || v->empty()) return absl::OkStatus();
  if (!absl::SimpleAtoi(*v, &out)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("environment %s='%s' is not an integer", name, *v));
  }
  return absl::OkStatus();
}

void EnvString(const EnvLookup& env, const char* name, std::string& out) {
  std::optional<std::string> v = env(name);
  if (v.has_value() && !v->empty()) out = *v;
}

}  // namespace

absl::Status ServerConfig::Validate() const {
  if (port < 0 || port > 65535) {
    return absl::InvalidArgumentError(absl::StrFormat("port %d is not in [0, 65535]", port));
  }
  if (bind.empty()) return absl::InvalidArgumentError("bind address is empty");
  if (data_dir.empty()) return absl::InvalidArgumentError("data_dir is empty");
  if (workers < 1 || workers > 256) {
    return absl::InvalidArgumentError(absl::StrFormat("workers %d is not in [1, 256]", workers));
  }
  if (max_scan_points < 100 || max_scan_points > 100'000'000) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_scan_points %d is not in [100, 100000000]", max_scan_points));
  }
  if (max_chunk_bytes < 12 || max_chunk_bytes > (4 << 20) - 1024) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_chunk_bytes %d is not in [12, %d] (gRPC's 4 MiB message limit)",
                        max_chunk_bytes, (4 << 20) - 1024));
  }
  if (max_sessions < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_sessions %d must be at least 1", max_sessions));
  }
  if (!(drain_seconds >= 0 && drain_seconds <= 3600)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("drain_seconds %g is not in [0, 3600]", drain_seconds));
  }
  if (!(job_timeout_seconds > 0 && job_timeout_seconds <= 7 * 86400)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("job_timeout_seconds %g is not in (0, 604800]", job_timeout_seconds));
  }
  if (max_job_attempts < 1 || max_job_attempts > 100) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_job_attempts %d is not in [1, 100]", max_job_attempts));
  }
  bool level_ok = false;
  for (const char* l : kLogLevels) level_ok = level_ok || log_level == l;
  if (!level_ok) {
    return absl::InvalidArgumentError(absl::StrCat(
        "log_level '", log_level, "' is not one of trace, debug, info, warn, error, off"));
  }
  if (feature_strategy != "refined" && feature_strategy != "paper") {
    return absl::InvalidArgumentError(
        absl::StrCat("feature.strategy '", feature_strategy, "' is not 'refined' or 'paper'"));
  }
  if (!(default_jig_leg_length_mm > 1 && default_jig_leg_length_mm < 1000)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "feature.default_jig_leg_length_mm %g is not in (1, 1000)", default_jig_leg_length_mm));
  }
  return absl::OkStatus();
}

EnvLookup ProcessEnv() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* v = std::getenv(name.c_str());
    if (v == nullptr) return std::nullopt;
    return std::string(v);
  };
}

absl::Status ApplyConfigYaml(const std::string& yaml_text, const std::string& origin,
                             ServerConfig& c) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s: not valid YAML (line %d): %s", origin, e.mark.line + 1, e.msg));
  }
  if (root.IsNull()) return absl::OkStatus();  // empty file
  if (!root.IsMap()) {
    return absl::InvalidArgumentError(absl::StrCat(origin, ": the top level must be a map"));
  }
  for (const auto& kv : root) {
    std::string key;
    try {
      key = kv.first.as<std::string>();
    } catch (const std::exception&) {
      return absl::InvalidArgumentError(absl::StrCat(origin, ": a key is not a string"));
    }
    const YAML::Node& v = kv.second;
    absl::Status s;
    if (key == "port") {
      s = ReadScalar(v, key, origin, c.port);
    } else if (key == "bind") {
      s = ReadScalar(v, key, origin, c.bind);
    } else if (key == "data_dir") {
      s = ReadScalar(v, key, origin, c.data_dir);
    } else if (key == "workers") {
      s = ReadScalar(v, key, origin, c.workers);
    } else if (key == "max_scan_points") {
      s = ReadScalar(v, key, origin, c.max_scan_points);
    } else if (key == "max_chunk_bytes") {
      s = ReadScalar(v, key, origin, c.max_chunk_bytes);
    } else if (key == "max_sessions") {
      s = ReadScalar(v, key, origin, c.max_sessions);
    } else if (key == "drain_seconds") {
      s = ReadScalar(v, key, origin, c.drain_seconds);
    } else if (key == "job_timeout_seconds") {
      s = ReadScalar(v, key, origin, c.job_timeout_seconds);
    } else if (key == "max_job_attempts") {
      s = ReadScalar(v, key, origin, c.max_job_attempts);
    } else if (key == "log_level") {
      s = ReadScalar(v, key, origin, c.log_level);
    } else if (key == "feature") {
      if (!v.IsMap()) {
        return absl::InvalidArgumentError(absl::StrCat(origin, ": 'feature' must be a map"));
      }
      for (const auto& fkv : v) {
        const std::string fkey = fkv.first.as<std::string>("");
        if (fkey == "strategy") {
          s = ReadScalar(fkv.second, "feature.strategy", origin, c.feature_strategy);
        } else if (fkey == "seed") {
          s = ReadScalar(fkv.second, "feature.seed", origin, c.feature_seed);
        } else if (fkey == "default_jig_leg_length_mm") {
          s = ReadScalar(fkv.second, "feature.default_jig_leg_length_mm", origin,
                         c.default_jig_leg_length_mm);
        } else {
          return absl::InvalidArgumentError(
              absl::StrFormat("%s: unknown key 'feature.%s' (line %d); known: strategy, seed, "
                              "default_jig_leg_length_mm",
                              origin, fkey, fkv.first.Mark().line + 1));
        }
        if (!s.ok()) return s;
      }
    } else {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: unknown key '%s' (line %d); known: port, bind, data_dir, workers, "
                          "max_scan_points, max_chunk_bytes, max_sessions, drain_seconds, "
                          "job_timeout_seconds, max_job_attempts, log_level, feature",
                          origin, key, kv.first.Mark().line + 1));
    }
    if (!s.ok()) return s;
  }
  return absl::OkStatus();
}

absl::Status ApplyConfigFile(const std::string& path, ServerConfig& config) {
  std::ifstream in(path);
  if (!in) {
    return absl::NotFoundError(absl::StrCat("config file '", path, "' cannot be read"));
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return ApplyConfigYaml(ss.str(), path, config);
}

absl::StatusOr<ParsedCommandLine> ParseCommandLine(const std::vector<std::string>& args,
                                                   const EnvLookup& env) {
  ParsedCommandLine out;
  CLI::App app{"calibd: the robot calibration service (gRPC, package calib.v1)", "calibd"};
  std::optional<int> port;
  std::optional<std::string> bind;
  std::optional<std::string> data_dir;
  std::optional<std::string> config_file;
  std::optional<int> workers;
  std::optional<int64_t> max_scan_points;
  std::optional<double> drain_seconds;
  std::optional<std::string> log_level;
  app.add_option("--port", port, "TCP port (default 50051; 0 = any free port) [CALIBD_PORT]");
  app.add_option("--bind", bind, "bind address (default 0.0.0.0) [CALIBD_BIND]");
  app.add_option("--data-dir", data_dir,
                 "directory of the SQLite store (default ./calib-data) [CALIBD_DATA_DIR]");
  app.add_option("--config", config_file, "YAML config file [CALIBD_CONFIG]");
  app.add_option("--workers", workers, "calibration job threads (default 2) [CALIBD_WORKERS]");
  app.add_option("--max-scan-points", max_scan_points,
                 "largest accepted scan, points (default 5000000) [CALIBD_MAX_SCAN_POINTS]");
  app.add_option("--drain-seconds", drain_seconds,
                 "on SIGTERM/SIGINT, how long in-flight calls may finish (default 10) "
                 "[CALIBD_DRAIN_SECONDS]");
  app.add_option("--log-level", log_level,
                 "trace|debug|info|warn|error|off (default info) [CALIBD_LOG_LEVEL]");
  app.set_version_flag("--version", "calibd 0.1.0");

  std::vector<std::string> rev(args.rbegin(), args.rend());
  if (!rev.empty()) rev.pop_back();  // program name
  try {
    app.parse(rev);
  } catch (const CLI::CallForHelp&) {
    out.exit_now = true;
    out.message = app.help();
    return out;
  } catch (const CLI::CallForVersion&) {
    out.exit_now = true;
    out.message = "calibd 0.1.0\n";
    return out;
  } catch (const CLI::ParseError& e) {
    return absl::InvalidArgumentError(absl::StrCat(e.what(), " (calibd --help lists the flags)"));
  }

  ServerConfig& c = out.config;
  // Config file: flag, else env.
  std::string file = config_file.value_or("");
  if (file.empty()) EnvString(env, "CALIBD_CONFIG", file);
  if (!file.empty()) {
    if (absl::Status s = ApplyConfigFile(file, c); !s.ok()) return s;
    c.config_file = file;
  }
  // Env over the file.
  if (absl::Status s = EnvInt(env, "CALIBD_PORT", c.port); !s.ok()) return s;
  EnvString(env, "CALIBD_BIND", c.bind);
  EnvString(env, "CALIBD_DATA_DIR", c.data_dir);
  if (absl::Status s = EnvInt(env, "CALIBD_WORKERS", c.workers); !s.ok()) return s;
  if (absl::Status s = EnvInt64(env, "CALIBD_MAX_SCAN_POINTS", c.max_scan_points); !s.ok()) {
    return s;
  }
  if (std::optional<std::string> v = env("CALIBD_DRAIN_SECONDS"); v.has_value() && !v->empty()) {
    if (!absl::SimpleAtod(*v, &c.drain_seconds)) {
      return absl::InvalidArgumentError(
          absl::StrCat("environment CALIBD_DRAIN_SECONDS='", *v, "' is not a number"));
    }
  }
  EnvString(env, "CALIBD_LOG_LEVEL", c.log_level);
  // Flags over everything.
  if (port) c.port = *port;
  if (bind) c.bind = *bind;
  if (data_dir) c.data_dir = *data_dir;
  if (workers) c.workers = *workers;
  if (max_scan_points) c.max_scan_points = *max_scan_points;
  if (drain_seconds) c.drain_seconds = *drain_seconds;
  if (log_level) c.log_level = *log_level;
  if (absl::Status s = c.Validate(); !s.ok()) return s;
  return out;
}

}  // namespace calib::server
