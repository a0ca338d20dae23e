// calibctl robots [--json] | robots get NAME | robots register FILE: the robot models.
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "service_common.h"

namespace calibctl {
namespace {

struct RobotsOptions {
  bool json = false;
  std::string name;  // get: the model; register: the name to register under
  std::string file;  // register: the model file
};

void PrintModels(const std::vector<v1::RobotModel>& models) {
  Table t({"name", "kind", "joints", "description"});
  for (const auto& m : models) {
    t.AddRow({m.name(), m.builtin() ? "built-in" : "custom", std::to_string(m.joint_count()),
              m.description()});
  }
  t.Print(std::cout);
}

void PrintModelDetails(const v1::RobotModel& m) {
  std::cout << absl::StrFormat("%s (%s, %d joints) %s\n", m.name(),
                               m.builtin() ? "built-in" : "custom", m.joint_count(),
                               m.description());
  Table t({"link", "a_mm", "alpha_deg", "d_mm", "theta_offset_deg", "beta_deg"});
  for (int i = 0; i < m.links_size(); ++i) {
    const auto& l = m.links(i);
    t.AddRow({std::to_string(i + 1), Fixed(l.a_mm(), 3), Fixed(l.alpha_deg(), 3),
              Fixed(l.d_mm(), 3), Fixed(l.theta_offset_deg(), 3), Fixed(l.beta_deg(), 3)});
  }
  t.Print(std::cout);
  std::cout << "tool_offset_mm " << Vec3Text(m.tool_offset_mm()) << "\n";
}

int RegisterModel(Client& c, const RobotsOptions& o) {
  std::ifstream in(o.file);
  if (!in) return Fail(absl::NotFoundError(absl::StrCat("cannot open model file ", o.file)));
  std::stringstream text;
  text << in.rdbuf();
  return PrintOne(c.CreateRobotModel(text.str(), o.name), o.json, MessageJson,
                  [](const std::vector<v1::RobotModel>& m) { std::cout << m[0].name() << "\n"; });
}

}  // namespace

void AddRobotsCommands(CLI::App& app, Context& ctx) {
  auto o = std::make_shared<RobotsOptions>();
  CLI::App* robots = app.add_subcommand("robots", "list robot models (or get / register one)");
  robots->add_flag("--json", o->json, "print JSON");
  CLI::App* get = robots->add_subcommand("get", "one robot model with its parameters");
  get->add_option("NAME", o->name, "model name, e.g. rb5-850")->required();
  get->add_flag("--json", o->json, "print JSON");
  CLI::App* reg = robots->add_subcommand("register", "register a custom model from a model file");
  reg->add_option("FILE", o->file, "model file (calib::kinematics format)")->required();
  reg->add_option("--name", o->name, "name to register it under (default: from the file)");
  reg->add_flag("--json", o->json, "print JSON");
  BindConnected(get, ctx, [o](Client& c) {
    return PrintOne(c.GetRobotModel(o->name), o->json, MessageJson,
                    [](const std::vector<v1::RobotModel>& m) { PrintModelDetails(m[0]); });
  });
  BindConnected(reg, ctx, [o](Client& c) { return RegisterModel(c, *o); });
  // `robots` alone lists the models. Its callback runs after a chosen sub-subcommand's,
  // which has set the action already.
  robots->callback([&ctx, o] {
    if (ctx.action) return;
    ctx.action = [&ctx, o]() -> int {
      absl::StatusOr<Client> client = ConnectClient(ctx);
      if (!client.ok()) return Fail(client.status());
      return PrintList(client->ListRobotModels(), o->json, MessageJson, PrintModels);
    };
  });
}

}  // namespace calibctl
