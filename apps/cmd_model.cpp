// tandem model export SKELETON.bvh -o character.xml [--mass KG] [--mapping FILE.toml] [--json]
#include <fmt/format.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "character.h"
#include "commands.h"
#include "tandem/io/file.h"
#include "tandem/physics/world.h"

namespace tandem::apps {
namespace {

struct ModelArgs {
  std::string skeleton;
  std::string output;
  runtime::CharacterOptions character;
  bool json = false;
};

int RunModelExport(const ModelArgs& args) {
  auto loaded = runtime::LoadCharacter("character", args.skeleton, args.character);
  if (!loaded) return Fail(loaded.error().message());
  const anim::BodyModel& body = loaded->setup.body;
  const anim::Skeleton& skeleton = loaded->setup.motion.skeleton;
  auto xml = physics::CharacterModelXml(physics::CharacterSpec{.name = "character", .body = body});
  if (!xml) return Fail(xml.error().message());
  if (auto st = io::WriteFileAtomic(args.output, *xml); !st) return Fail(st.error().message());

  if (args.json) {
    nlohmann::json bodies = nlohmann::json::array();
    for (const anim::Body& b : body.bodies) {
      bodies.push_back({{"name", b.name},
                        {"joint", skeleton.names[b.joint]},
                        {"merged_joints", b.merged_joints.size()},
                        {"mass_kg", b.mass},
                        {"radius_m", b.radius}});
    }
    nlohmann::json j{{"skeleton", args.skeleton},
                     {"output", args.output},
                     {"bodies", bodies},
                     {"total_mass_kg", body.total_mass},
                     {"floor_height_m", loaded->setup.preparation.floor.height}};
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%-12s %-28s %6s %8s\n", "body", "starts at joint", "joints", "mass kg");
  for (const anim::Body& b : body.bodies) {
    std::printf("%-12s %-28s %6zu %8.2f\n", b.name.c_str(), skeleton.names[b.joint].c_str(),
                b.merged_joints.size(), b.mass);
  }
  std::printf("wrote %s (%d bodies, %.1f kg); open it with: mujoco-simulate %s\n",
              args.output.c_str(), body.num_bodies(), body.total_mass, args.output.c_str());
  return 0;
}

}  // namespace

CommandRunner AddModelCommand(CLI::App& app) {
  auto args = std::make_shared<ModelArgs>();
  CLI::App* cmd = app.add_subcommand("model", "Simulated body models of capture skeletons");
  cmd->require_subcommand(1);
  CLI::App* exp = cmd->add_subcommand("export", "Write the MuJoCo model (MJCF) of a skeleton");
  exp->add_option("skeleton", args->skeleton, "BVH file whose skeleton to model")->required();
  exp->add_option("-o,--output", args->output, "MJCF file to write")->required();
  AddCharacterOptions(*exp, args->character);
  exp->add_flag("--json", args->json, "Print machine-readable JSON (keys in docs/cli.md)");
  return [args] { return RunModelExport(*args); };
}

}  // namespace tandem::apps
