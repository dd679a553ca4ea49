// tandem: the command-line tool. Subcommands only wire libraries together.
#include <cstdio>
#include <map>

#include "commands.h"

namespace tandem::apps {

int Fail(const std::string& message) {
  std::fprintf(stderr, "tandem: %s\n", message.c_str());
  return 1;
}

}  // namespace tandem::apps

int main(int argc, char** argv) {
  using namespace tandem::apps;
  CLI::App app{"Tandem: hybrid kinematic/dynamic character animation", "tandem"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "tandem 0.1.0");

  std::map<const CLI::App*, CommandRunner> runners;
  auto add = [&](CommandRunner runner) { runners[app.get_subcommands({}).back()] = runner; };
  add(AddInfoCommand(app));
  add(AddConvertCommand(app));
  add(AddModelCommand(app));
  add(AddRunCommand(app));
  add(AddCipcCommand(app));
  add(AddRecognizeCommand(app));
#ifdef TANDEM_WITH_SERVER
  add(AddServeCommand(app));
  add(AddPerformCommand(app));
#endif

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version are "errors" that exit 0; real usage errors get one line
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "tandem: %s (see tandem --help)\n", e.what());
    return 2;
  }
  for (const CLI::App* sub : app.get_subcommands()) {
    if (auto it = runners.find(sub); it != runners.end()) return it->second();
  }
  return Fail("no command given (see tandem --help)");
}
