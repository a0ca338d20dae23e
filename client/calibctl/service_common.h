// What every calibctl command that talks to calibd shares: connecting with the global
// options, binding a command body to a CLI11 subcommand, and printing messages or lists of
// them as JSON or as a table.
#ifndef CALIB_CLIENT_CALIBCTL_SERVICE_COMMON_H_
#define CALIB_CLIENT_CALIBCTL_SERVICE_COMMON_H_

#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/status/statusor.h"
#include "calib/client/client.h"
#include "commands.h"
#include "nlohmann/json.hpp"
#include "output.h"

namespace calibctl {

using calib::client::Client;
namespace v1 = calib::v1;

// A client of ctx.server with ctx.timeout_s as the call deadline; waits at most
// min(timeout, 10 s) for the server to answer. UNAVAILABLE (naming the address) when it
// does not.
absl::StatusOr<Client> ConnectClient(const Context& ctx);

// Makes `body` (int(Client&)) the action of `cmd`: when `cmd` is chosen,
// main() connects (exit 1 with the error when that fails) and returns body's exit code.
template <typename Body>
void BindConnected(CLI::App* cmd, Context& ctx, Body body) {
  BindAction(cmd, ctx, [&ctx, body]() -> int {
    absl::StatusOr<Client> client = ConnectClient(ctx);
    if (!client.ok()) return Fail(client.status());
    return body(*client);
  });
}

// A flag whose value goes straight into one field of a request message, through the
// field's generated setter; a flag not given leaves the field unset (0).
template <typename Message, typename T>
CLI::Option* AddField(CLI::App* cmd, const std::string& flag, Message* message,
                      void (Message::*set)(T), const std::string& help) {
  return cmd->add_option_function<T>(
      flag, [message, set](T value) { (message->*set)(value); }, help);
}

// Prints `item`: its JSON (`to_json(item)`) when `json`, else the table
// `print_table({item})`. Returns kExitOk, or Fail(status) when `item` is an error.
template <typename T, typename ToJson, typename PrintTable>
int PrintOne(const absl::StatusOr<T>& item, bool json, ToJson to_json, PrintTable print_table) {
  if (!item.ok()) return Fail(item.status());
  if (json) {
    PrintJson(to_json(*item));
  } else {
    print_table(std::vector<T>{*item});
  }
  return kExitOk;
}

// Prints `items`: a JSON array of `to_json(item)` when `json`, else `print_table(items)`.
// Returns kExitOk, or Fail(status) when `items` is an error.
template <typename T, typename ToJson, typename PrintTable>
int PrintList(const absl::StatusOr<std::vector<T>>& items, bool json, ToJson to_json,
              PrintTable print_table) {
  if (!items.ok()) return Fail(items.status());
  if (json) {
    nlohmann::json array = nlohmann::json::array();
    for (const T& item : *items) array.push_back(to_json(item));
    PrintJson(array);
  } else {
    print_table(*items);
  }
  return kExitOk;
}

// The default `to_json` of PrintOne / PrintList: the message itself (ProtoJson).
inline nlohmann::json MessageJson(const google::protobuf::Message& message) {
  return ProtoJson(message);
}

// "2024-05-01 12:00:00" (UTC), or "-" for an unset timestamp.
std::string TimestampText(const google::protobuf::Timestamp& t);

// "x y z" with `digits` decimals.
std::string Vec3Text(const v1::Vec3& v, int digits = 3);

// "x,y,z" (mm) of the flag `flag`: InvalidArgument naming the flag for anything else.
absl::StatusOr<v1::Vec3> ParseVec3(const std::string& text, const char* flag);

}  // namespace calibctl

#endif  // CALIB_CLIENT_CALIBCTL_SERVICE_COMMON_H_
