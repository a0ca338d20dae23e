// calibctl sessions create | list | get SESSION | delete SESSION.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "service_common.h"

namespace calibctl {
namespace {

struct SessionsOptions {
  bool json = false;
  std::string id;  // get, delete
  // create
  std::string robot = "rb5-850";
  std::string name;
  double leg_length_mm = 0;
};

void PrintSessions(const std::vector<v1::Session>& sessions) {
  Table t({"session_id", "robot_model", "joints", "captures", "accepted", "created", "name"});
  for (const auto& s : sessions) {
    t.AddRow({s.session_id(), s.robot_model(), std::to_string(s.joint_count()),
              std::to_string(s.capture_count()), std::to_string(s.accepted_capture_count()),
              TimestampText(s.create_time()), s.display_name()});
  }
  t.Print(std::cout);
}

}  // namespace

void AddSessionsCommands(CLI::App& app, Context& ctx) {
  auto o = std::make_shared<SessionsOptions>();
  CLI::App* sessions = app.add_subcommand("sessions", "calibration sessions");
  sessions->require_subcommand(1);

  CLI::App* create = sessions->add_subcommand("create", "create a session; prints its id");
  create->add_option("--robot", o->robot, "robot model name")->capture_default_str();
  create->add_option("--name", o->name, "display name");
  create->add_option("--leg-length-mm", o->leg_length_mm, "jig edge length (0 = 50 mm)");
  create->add_flag("--json", o->json, "print the session as JSON");
  BindConnected(create, ctx, [o](Client& c) {
    return PrintOne(
        c.CreateSession(o->robot, o->name, o->leg_length_mm), o->json, MessageJson,
        [](const std::vector<v1::Session>& s) { std::cout << s[0].session_id() << "\n"; });
  });

  CLI::App* list = sessions->add_subcommand("list", "list sessions, newest first");
  list->add_flag("--json", o->json, "print JSON");
  BindConnected(list, ctx, [o](Client& c) {
    return PrintList(c.ListSessions(), o->json, MessageJson, PrintSessions);
  });

  CLI::App* get = sessions->add_subcommand("get", "one session");
  get->add_option("SESSION", o->id, "session id")->required();
  get->add_flag("--json", o->json, "print JSON");
  BindConnected(get, ctx, [o](Client& c) {
    return PrintOne(c.GetSession(o->id), o->json, MessageJson, PrintSessions);
  });

  CLI::App* del = sessions->add_subcommand("delete", "delete a session with its captures and jobs");
  del->add_option("SESSION", o->id, "session id")->required();
  BindConnected(del, ctx, [o](Client& c) {
    if (absl::Status s = c.DeleteSession(o->id); !s.ok()) return Fail(s);
    std::cout << "deleted " << o->id << "\n";
    return kExitOk;
  });
}

}  // namespace calibctl
