#include "server/config.h"

#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iterator>
#include <optional>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/string_view.h"
#include "calib/base/file.h"
#include "calib/base/status_macros.h"
#include "calib/storage/postgres_store.h"
#include "server/ingest/upload_assembler.h"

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

// Environment value -> field, with a clear error naming the variable. Unset or empty:
// `out` keeps its value.
template <typename T>
absl::Status EnvNumber(const EnvLookup& env, const char* name, T& out) {
  std::optional<std::string> v = env(name);
  if (!v.has_value() || v->empty()) return absl::OkStatus();
  constexpr bool kReal = std::is_floating_point_v<T>;
  bool parsed = false;
  if constexpr (kReal) {
    parsed = absl::SimpleAtod(*v, &out);
  } else {
    parsed = absl::SimpleAtoi(*v, &out);
  }
  if (!parsed) {
    return absl::InvalidArgumentError(absl::StrFormat("environment %s='%s' is not %s", name, *v,
                                                      kReal ? "a number" : "an integer"));
  }
  return absl::OkStatus();
}

void EnvString(const EnvLookup& env, const char* name, std::string& out) {
  std::optional<std::string> v = env(name);
  if (v.has_value() && !v->empty()) out = *v;
}

// The config file's keys: one table per map (the top level, `feature:`), each key with
// the ServerConfig field it sets.
using ConfigField =
    std::variant<int ServerConfig::*, int64_t ServerConfig::*, uint64_t ServerConfig::*,
                 double ServerConfig::*, std::string ServerConfig::*,
                 std::vector<std::string> ServerConfig::*>;
struct ConfigKey {
  const char* name;
  ConfigField field;
};

const ConfigKey kTopLevelKeys[] = {
    {"port", &ServerConfig::port},
    {"bind", &ServerConfig::bind},
    {"data_dir", &ServerConfig::data_dir},
    {"workers", &ServerConfig::workers},
    {"max_scan_points", &ServerConfig::max_scan_points},
    {"max_chunk_bytes", &ServerConfig::max_chunk_bytes},
    {"max_sessions", &ServerConfig::max_sessions},
    {"drain_seconds", &ServerConfig::drain_seconds},
    {"job_timeout_seconds", &ServerConfig::job_timeout_seconds},
    {"max_job_deadline_seconds", &ServerConfig::max_job_deadline_seconds},
    {"max_job_attempts", &ServerConfig::max_job_attempts},
    {"job_lease_seconds", &ServerConfig::job_lease_seconds},
    {"max_upload_bytes_in_flight", &ServerConfig::max_upload_bytes_in_flight},
    {"upload_idle_timeout_seconds", &ServerConfig::upload_idle_timeout_seconds},
    {"grpc_memory_bytes", &ServerConfig::grpc_memory_bytes},
    {"grpc_max_threads", &ServerConfig::grpc_max_threads},
    {"log_level", &ServerConfig::log_level},
    {"http_port", &ServerConfig::http_port},
    {"http_address", &ServerConfig::http_address},
    {"tls_cert", &ServerConfig::tls_cert_file},
    {"tls_key", &ServerConfig::tls_key_file},
    {"tls_client_ca", &ServerConfig::tls_client_ca_file},
    {"auth_tokens", &ServerConfig::auth_tokens_file},
    {"auth_open_methods", &ServerConfig::auth_open_methods},
    {"database_url", &ServerConfig::database_url},
    {"metrics_port", &ServerConfig::metrics_port},
    {"metrics_address", &ServerConfig::metrics_address},
};

// The flags CLI11 reads as text, each with its environment variable and the ServerConfig
// field it sets: the security flags (a file name or list, taken as it is), the memory
// limits and the metrics endpoint (a number, the flag's text parsed like its environment
// variable; an address as it is).
struct TextFlag {
  const char* flag;
  const char* env;
  std::variant<std::string ServerConfig::*, int ServerConfig::*, int64_t ServerConfig::*,
               double ServerConfig::*>
      field;
  const char* help;
};
const TextFlag kTextFlags[] = {
    // Security.
    {"--tls-cert", "CALIBD_TLS_CERT", &ServerConfig::tls_cert_file,
     "PEM certificate (chain) of the server; with --tls-key: serve TLS only"},
    {"--tls-key", "CALIBD_TLS_KEY", &ServerConfig::tls_key_file,
     "PEM private key of --tls-cert (unencrypted)"},
    {"--tls-client-ca", "CALIBD_TLS_CLIENT_CA", &ServerConfig::tls_client_ca_file,
     "PEM CA certificate(s): require client certificates signed by it (mutual TLS)"},
    {"--auth-tokens", "CALIBD_AUTH_TOKENS", &ServerConfig::auth_tokens_file,
     "YAML token file (name, role, sha256 per token): require 'authorization: Bearer TOKEN'; "
     "re-read on SIGHUP"},
    // Replicas.
    {"--job-lease-seconds", "CALIBD_JOB_LEASE_SECONDS", &ServerConfig::job_lease_seconds,
     "with --database-url: the lease a replica holds on a job it runs, renewed every third of "
     "it; a dead replica's jobs are taken over after it (default 30)"},
    // The read-only web view.
    {"--http-port", "CALIBD_HTTP_PORT", &ServerConfig::http_port,
     "port of the read-only web view (HTTP, or HTTPS with --tls-cert; tokens as on the gRPC "
     "port); -1 = off (default), 0 = any free port"},
    {"--http-address", "CALIBD_HTTP_ADDRESS", &ServerConfig::http_address,
     "listen address of the web view (default: --bind)"},
    // Memory limits.
    {"--max-upload-bytes-in-flight", "CALIBD_MAX_UPLOAD_BYTES_IN_FLIGHT",
     &ServerConfig::max_upload_bytes_in_flight,
     "server-wide budget of upload bytes in flight (12 per declared point); an upload beyond "
     "it gets RESOURCE_EXHAUSTED at once (default 536870912 = 512 MiB)"},
    {"--upload-idle-timeout-seconds", "CALIBD_UPLOAD_IDLE_TIMEOUT_SECONDS",
     &ServerConfig::upload_idle_timeout_seconds,
     "an upload stream that sends nothing for this long ends with DEADLINE_EXCEEDED "
     "(default 30)"},
    {"--grpc-memory-bytes", "CALIBD_GRPC_MEMORY_BYTES", &ServerConfig::grpc_memory_bytes,
     "gRPC resource quota: transport memory (default 268435456 = 256 MiB)"},
    {"--grpc-max-threads", "CALIBD_GRPC_MAX_THREADS", &ServerConfig::grpc_max_threads,
     "gRPC resource quota: threads serving calls; beyond it calls get RESOURCE_EXHAUSTED "
     "(default 64)"},
    // Metrics.
    {"--metrics-port", "CALIBD_METRICS_PORT", &ServerConfig::metrics_port,
     "serve Prometheus metrics over HTTP at /metrics on this port (default -1 = off; 0 = any "
     "free port)"},
    {"--metrics-address", "CALIBD_METRICS_ADDRESS", &ServerConfig::metrics_address,
     "listen address of the metrics endpoint (default 127.0.0.1; 0.0.0.0 to be scraped from "
     "other hosts)"},
};

// Sets the field of `f` from `lookup(name)` when that is set and not empty: a string as it
// is, a number parsed by EnvNumber (InvalidArgument naming `name` when it is not one).
absl::Status ApplyTextFlag(const TextFlag& f, const EnvLookup& lookup, const char* name,
                           ServerConfig& c) {
  return std::visit(
      [&](auto member) {
        if constexpr (std::is_same_v<decltype(member), std::string ServerConfig::*>) {
          EnvString(lookup, name, c.*member);
          return absl::OkStatus();
        } else {
          return EnvNumber(lookup, name, c.*member);
        }
      },
      f.field);
}

const ConfigKey kFeatureKeys[] = {
    {"strategy", &ServerConfig::feature_strategy},
    {"seed", &ServerConfig::feature_seed},
    {"default_jig_leg_length_mm", &ServerConfig::default_jig_leg_length_mm},
};

// Sets the field of `key` (in `keys`, named `prefix` + key in messages) from `value`.
// Unknown keys are InvalidArgument listing the known ones (and `more_known`).
template <size_t N>
absl::Status ApplyKey(const ConfigKey (&keys)[N], absl::string_view prefix,
                      absl::string_view more_known, const std::string& key, int line,
                      const YAML::Node& value, const std::string& origin, ServerConfig& c) {
  for (const ConfigKey& k : keys) {
    if (key != k.name) continue;
    return std::visit(
        [&](auto member) {
          return ReadScalar(value, absl::StrCat(prefix, key), origin, c.*member);
        },
        k.field);
  }
  std::vector<absl::string_view> known;
  for (const ConfigKey& k : keys) known.push_back(k.name);
  return absl::InvalidArgumentError(absl::StrFormat("%s: unknown key '%s%s' (line %d); known: %s%s",
                                                    origin, prefix, key, line + 1,
                                                    absl::StrJoin(known, ", "), more_known));
}

}  // namespace

absl::Status ServerConfig::Validate() const {
  if (port < 0 || port > 65535) {
    return absl::InvalidArgumentError(absl::StrFormat("port %d is not in [0, 65535]", port));
  }
  if (bind.empty()) return absl::InvalidArgumentError("bind address is empty");
  if (data_dir.empty()) return absl::InvalidArgumentError("data_dir is empty");
  if (!database_url.empty() && !storage::IsPostgresUrl(database_url)) {
    return absl::InvalidArgumentError(
        "database_url does not start with postgresql:// or postgres://: give a PostgreSQL URL "
        "(postgresql://USER@HOST:PORT/DATABASE), or none for SQLite in data_dir");
  }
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
  if (!(max_job_deadline_seconds > 0 && max_job_deadline_seconds <= 7 * 86400)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "max_job_deadline_seconds %g is not in (0, 604800]", max_job_deadline_seconds));
  }
  if (job_timeout_seconds > max_job_deadline_seconds) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "job_timeout_seconds %g (the default job deadline) exceeds max_job_deadline_seconds %g: "
        "lower it or raise the maximum",
        job_timeout_seconds, max_job_deadline_seconds));
  }
  if (max_job_attempts < 1 || max_job_attempts > 100) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_job_attempts %d is not in [1, 100]", max_job_attempts));
  }
  if (!(job_lease_seconds >= 1 && job_lease_seconds <= 3600)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "job_lease_seconds %g is not in [1, 3600] (the lease of a replica on a running job)",
        job_lease_seconds));
  }
  if (max_upload_bytes_in_flight < kBytesPerPoint * max_scan_points ||
      max_upload_bytes_in_flight > (int64_t{1} << 40)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_upload_bytes_in_flight %d is not in [%d, %d]: at least one scan of "
                        "max_scan_points (%d points x %d bytes) must fit",
                        max_upload_bytes_in_flight, kBytesPerPoint * max_scan_points,
                        int64_t{1} << 40, max_scan_points, kBytesPerPoint));
  }
  if (!(upload_idle_timeout_seconds > 0 && upload_idle_timeout_seconds <= 3600)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "upload_idle_timeout_seconds %g is not in (0, 3600]", upload_idle_timeout_seconds));
  }
  if (grpc_memory_bytes < (int64_t{16} << 20) || grpc_memory_bytes > (int64_t{1} << 40)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("grpc_memory_bytes %d is not in [16777216 (16 MiB), %d]", grpc_memory_bytes,
                        int64_t{1} << 40));
  }
  if (grpc_max_threads < 2 || grpc_max_threads > 4096) {
    return absl::InvalidArgumentError(
        absl::StrFormat("grpc_max_threads %d is not in [2, 4096]", grpc_max_threads));
  }
  if (http_port < -1 || http_port > 65535) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "http_port %d is not in [-1, 65535] (-1 = no web view, 0 = any free port)", http_port));
  }
  if (http_port > 0 && http_port == port && (http_address.empty() || http_address == bind)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "http_port %d is the gRPC port too: give the web view its own port", http_port));
  }
  if (metrics_port < -1 || metrics_port > 65535) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "metrics_port %d is not in [-1, 65535] (-1: no metrics endpoint)", metrics_port));
  }
  if (metrics_port >= 0 && metrics_port == port && port != 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "metrics_port %d is the gRPC port: give the metrics endpoint a port of its own",
        metrics_port));
  }
  if (metrics_port >= 0 && metrics_address.empty()) {
    return absl::InvalidArgumentError("metrics_address is empty");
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
  if (tls_cert_file.empty() != tls_key_file.empty()) {
    return absl::InvalidArgumentError(
        "tls_cert and tls_key go together: give both (TLS) or neither (plaintext)");
  }
  if (!tls_client_ca_file.empty() && tls_cert_file.empty()) {
    return absl::InvalidArgumentError(
        "tls_client_ca (mutual TLS) needs TLS: give tls_cert and tls_key too");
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
    if (key != "feature") {
      RETURN_IF_ERROR(
          ApplyKey(kTopLevelKeys, "", ", feature", key, kv.first.Mark().line, v, origin, c));
      continue;
    }
    if (!v.IsMap()) {
      return absl::InvalidArgumentError(absl::StrCat(origin, ": 'feature' must be a map"));
    }
    for (const auto& fkv : v) {
      RETURN_IF_ERROR(ApplyKey(kFeatureKeys, "feature.", "", fkv.first.as<std::string>(""),
                               fkv.first.Mark().line, fkv.second, origin, c));
    }
  }
  return absl::OkStatus();
}

absl::Status ApplyConfigFile(const std::string& path, ServerConfig& config) {
  ASSIGN_OR_RETURN(const std::string text, base::ReadFileToString(path, "config file"));
  return ApplyConfigYaml(text, path, config);
}

absl::StatusOr<ParsedCommandLine> ParseCommandLine(const std::vector<std::string>& args,
                                                   const EnvLookup& env) {
  ParsedCommandLine out;
  CLI::App app{"calibd: the robot calibration service (gRPC, package calib.v1)", "calibd"};
  std::optional<int> port;
  std::optional<std::string> bind;
  std::optional<std::string> data_dir;
  std::optional<std::string> database_url;
  std::optional<std::string> config_file;
  std::optional<int> workers;
  std::optional<int64_t> max_scan_points;
  std::optional<double> drain_seconds;
  std::optional<double> max_job_deadline_seconds;
  std::optional<std::string> log_level;
  // The typed flags, in --help's order; each help names its environment variable.
  using FlagValue = std::variant<std::optional<int>*, std::optional<int64_t>*,
                                 std::optional<double>*, std::optional<std::string>*>;
  const struct {
    const char* flag;
    FlagValue value;
    const char* help;
  } typed_flags[] = {
      {"--port", &port, "TCP port (default 50051; 0 = any free port) [CALIBD_PORT]"},
      {"--bind", &bind, "bind address (default 0.0.0.0) [CALIBD_BIND]"},
      {"--data-dir", &data_dir,
       "directory of the SQLite store (default ./calib-data) [CALIBD_DATA_DIR]"},
      {"--database-url", &database_url,
       "PostgreSQL store, postgresql://USER@HOST:PORT/DATABASE (default: SQLite in "
       "--data-dir) [CALIBD_DATABASE_URL]"},
      {"--config", &config_file, "YAML config file [CALIBD_CONFIG]"},
      {"--workers", &workers, "calibration job threads (default 2) [CALIBD_WORKERS]"},
      {"--max-scan-points", &max_scan_points,
       "largest accepted scan, points (default 5000000) [CALIBD_MAX_SCAN_POINTS]"},
      {"--drain-seconds", &drain_seconds,
       "on SIGTERM/SIGINT, how long in-flight calls may finish (default 10) "
       "[CALIBD_DRAIN_SECONDS]"},
      {"--max-job-deadline-seconds", &max_job_deadline_seconds,
       "largest deadline_seconds a calibration job may ask for (default 86400) "
       "[CALIBD_MAX_JOB_DEADLINE_SECONDS]"},
      {"--log-level", &log_level,
       "trace|debug|info|warn|error|off (default info) [CALIBD_LOG_LEVEL]"},
  };
  for (const auto& f : typed_flags) {
    std::visit([&](auto* value) { app.add_option(f.flag, *value, f.help); }, f.value);
  }
  std::optional<std::string> text_values[std::size(kTextFlags)];
  for (std::size_t i = 0; i < std::size(kTextFlags); ++i) {
    app.add_option(kTextFlags[i].flag, text_values[i],
                   absl::StrCat(kTextFlags[i].help, " [", kTextFlags[i].env, "]"));
  }
  std::vector<std::string> open_methods;
  CLI::Option* open_methods_flag =
      app.add_option("--auth-open-methods", open_methods,
                     "comma-separated services or service/methods that need no token (default: "
                     "health and reflection; \"\" = none) [CALIBD_AUTH_OPEN_METHODS]")
          ->delimiter(',');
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
    RETURN_IF_ERROR(ApplyConfigFile(file, c));
    c.config_file = file;
  }
  // Env over the file.
  RETURN_IF_ERROR(EnvNumber(env, "CALIBD_PORT", c.port));
  EnvString(env, "CALIBD_BIND", c.bind);
  EnvString(env, "CALIBD_DATA_DIR", c.data_dir);
  EnvString(env, "CALIBD_DATABASE_URL", c.database_url);
  RETURN_IF_ERROR(EnvNumber(env, "CALIBD_WORKERS", c.workers));
  RETURN_IF_ERROR(EnvNumber(env, "CALIBD_MAX_SCAN_POINTS", c.max_scan_points));
  RETURN_IF_ERROR(EnvNumber(env, "CALIBD_DRAIN_SECONDS", c.drain_seconds));
  RETURN_IF_ERROR(EnvNumber(env, "CALIBD_MAX_JOB_DEADLINE_SECONDS", c.max_job_deadline_seconds));
  EnvString(env, "CALIBD_LOG_LEVEL", c.log_level);
  for (const TextFlag& f : kTextFlags) {
    RETURN_IF_ERROR(ApplyTextFlag(f, env, f.env, c));
  }
  if (std::optional<std::string> v = env("CALIBD_AUTH_OPEN_METHODS"); v.has_value()) {
    c.auth_open_methods = absl::StrSplit(*v, ',', absl::SkipEmpty());
  }
  // Flags over everything.
  if (port) c.port = *port;
  if (bind) c.bind = *bind;
  if (data_dir) c.data_dir = *data_dir;
  if (database_url) c.database_url = *database_url;
  if (workers) c.workers = *workers;
  if (max_scan_points) c.max_scan_points = *max_scan_points;
  if (drain_seconds) c.drain_seconds = *drain_seconds;
  if (max_job_deadline_seconds) c.max_job_deadline_seconds = *max_job_deadline_seconds;
  if (log_level) c.log_level = *log_level;
  for (std::size_t i = 0; i < std::size(kTextFlags); ++i) {
    if (!text_values[i]) continue;
    const TextFlag& f = kTextFlags[i];
    const std::string value = *text_values[i];
    if (const auto* text = std::get_if<std::string ServerConfig::*>(&f.field)) {
      c.** text = value;  // as it is, even empty
      continue;
    }
    // A number: the flag's text parsed like its environment variable (same rules).
    const EnvLookup flag_value = [&](const std::string&) -> std::optional<std::string> {
      return value;
    };
    if (!ApplyTextFlag(f, flag_value, f.flag, c).ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat(f.flag, " ", value, ": not a number (calibd --help)"));
    }
  }
  if (open_methods_flag->count() > 0) {
    c.auth_open_methods.clear();
    for (const std::string& m : open_methods) {
      if (!m.empty()) c.auth_open_methods.push_back(m);
    }
  }
  RETURN_IF_ERROR(c.Validate());
  return out;
}

}  // namespace calib::server
