// aofield: one CLI over the project's libraries.
#include <cstdio>
#include <map>

#include "base/error.h"
#include "base/manifest.h"
#include "cmd/commands.h"

int main(int argc, char** argv) {
  CLI::App app{"aofield: ambient occlusion fields and decals (bake, apply, measure)"};
  app.set_version_flag("--version", aof::toolVersion());
  app.require_subcommand(1);
  std::map<CLI::App*, aof::cmd::Action> actions;
  auto add = [&](aof::cmd::Action (*registrar)(CLI::App&)) {
    const size_t before = app.get_subcommands({}).size();
    aof::cmd::Action a = registrar(app);
    actions[app.get_subcommands({})[before]] = std::move(a);
  };
  add(aof::cmd::addBakeCommand);
  add(aof::cmd::addGbufferCommand);
  add(aof::cmd::addApplyCommand);
  add(aof::cmd::addTruthCommand);
  add(aof::cmd::addCompareCommand);
  add(aof::cmd::addReportCommand);
  add(aof::cmd::addServeCommand);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    for (auto& [sub, action] : actions)
      if (sub->parsed()) return action();
  } catch (const aof::Error& e) {
    std::fprintf(stderr, "aofield: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aofield: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
