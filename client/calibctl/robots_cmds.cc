// calibctl robots [--json] | robots get NAME | robots register FILE [--base LINK --tip LINK]:
// the robot models. A .urdf FILE is sent as a URDF (the server converts the chain).
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "calib/base/file.h"
#include "service_common.h"

namespace calibctl {
namespace {

struct RobotsOptions {
  bool json = false;
  std::string name;                 // get: the model; register: the name to register under
  std::string file;                 // register: the model file or URDF
  std::string base_link, tip_link;  // register FILE.urdf: the chain
};

bool IsUrdfPath(const std::string& path) {
  const std::string lower = absl::AsciiStrToLower(path);
  return absl::EndsWith(lower, ".urdf") || absl::EndsWith(lower, ".xml");
}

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
  Table t({"link", "joint", "a_mm", "alpha_deg", "d_mm", "theta_offset_deg", "beta_deg", "limits"});
  for (int i = 0; i < m.links_size(); ++i) {
    const auto& l = m.links(i);
    const bool prismatic = l.joint_type() == v1::JOINT_TYPE_PRISMATIC;
    const std::string limits =
        prismatic ? absl::StrFormat("[%g, %g] mm", l.joint_min_mm(), l.joint_max_mm())
                  : absl::StrFormat("[%g, %g] deg", l.joint_min_deg(), l.joint_max_deg());
    t.AddRow({std::to_string(i + 1), prismatic ? "prismatic" : "revolute", Fixed(l.a_mm(), 3),
              Fixed(l.alpha_deg(), 3), Fixed(l.d_mm(), 3), Fixed(l.theta_offset_deg(), 3),
              Fixed(l.beta_deg(), 3), limits});
  }
  t.Print(std::cout);
  std::cout << "tool_offset_mm " << Vec3Text(m.tool_offset_mm()) << "\n";
  if (m.has_base_xyz_mm() || m.has_base_rpy_deg()) {
    std::cout << "base_xyz_mm " << Vec3Text(m.base_xyz_mm()) << "  base_rpy_deg "
              << Vec3Text(m.base_rpy_deg()) << "\n";
  }
}

int RegisterModel(Client& c, const RobotsOptions& o) {
  const bool urdf = IsUrdfPath(o.file);
  if (urdf && (o.base_link.empty() || o.tip_link.empty())) {
    return UsageError("robots register " + o.file +
                      ": a URDF needs --base LINK and --tip LINK (the serial chain to convert)");
  }
  if (!urdf && (!o.base_link.empty() || !o.tip_link.empty())) {
    return UsageError("robots register: --base / --tip are for a URDF file (.urdf or .xml)");
  }
  const absl::StatusOr<std::string> text = calib::base::ReadFileToString(o.file, "model file");
  if (!text.ok()) return Fail(text.status());
  absl::StatusOr<v1::RobotModel> created =
      urdf ? c.CreateRobotModelFromUrdf(*text, o.base_link, o.tip_link, o.name)
           : c.CreateRobotModel(*text, o.name);
  return PrintOne(std::move(created), o.json, MessageJson,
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
  reg->add_option("FILE", o->file,
                  "model file (.yaml/.yml/.json, calib::kinematics format) or URDF (.urdf/.xml)")
      ->required();
  reg->add_option("--base", o->base_link, "URDF: the chain's base link");
  reg->add_option("--tip", o->tip_link,
                  "URDF: the chain's tip link (its origin becomes the tool offset)");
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
