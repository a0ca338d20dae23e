// Fuzz target: calibd's YAML config (server/config.h ApplyConfigYaml). Any status is fine;
// a config that applies is validated like the real one.
#include <cstddef>
#include <cstdint>
#include <string>

#include "server/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  calib::server::ServerConfig config;
  if (calib::server::ApplyConfigYaml(text, "fuzz", config).ok()) (void)config.Validate();
  return 0;
}
