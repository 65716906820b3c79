// The aofield subcommands: each registers its options on the CLI11 app and returns the
// action to run when it is chosen.
#pragma once

#include <functional>

#include <CLI/CLI.hpp>

namespace aof::cmd {

using Action = std::function<int()>;

Action addBakeCommand(CLI::App& app);
Action addGbufferCommand(CLI::App& app);
Action addApplyCommand(CLI::App& app);
Action addTruthCommand(CLI::App& app);
Action addCompareCommand(CLI::App& app);
Action addReportCommand(CLI::App& app);
Action addServeCommand(CLI::App& app);

}  // namespace aof::cmd
