#include "offline_commands.hpp"

namespace retarget::tools::offline {
void AddPlanCommand(CLI::App& app, int& exit_code);
void AddSweepCommand(CLI::App& app, int& exit_code);
void AddFleetCommand(CLI::App& app, int& exit_code);
}  // namespace retarget::tools::offline

void AddOfflineCommands(CLI::App& app, int& exit_code) {
  retarget::tools::offline::AddPlanCommand(app, exit_code);
  retarget::tools::offline::AddSweepCommand(app, exit_code);
  retarget::tools::offline::AddFleetCommand(app, exit_code);
}
