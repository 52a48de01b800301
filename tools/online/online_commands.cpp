#include "online_commands.hpp"

namespace retarget::tools {
void AddRequestCommand(CLI::App& app, int& exit_code);
void AddStopCommand(CLI::App& app, int& exit_code);
void AddEchoCommand(CLI::App& app, int& exit_code);
void AddRecordCommand(CLI::App& app, int& exit_code);
void AddUpCommand(CLI::App& app, int& exit_code);
void AddPlotCommand(CLI::App& app, int& exit_code);
}  // namespace retarget::tools

void AddOnlineCommands(CLI::App& app, int& exit_code) {
  retarget::tools::AddUpCommand(app, exit_code);
  retarget::tools::AddRequestCommand(app, exit_code);
  retarget::tools::AddStopCommand(app, exit_code);
  retarget::tools::AddEchoCommand(app, exit_code);
  retarget::tools::AddRecordCommand(app, exit_code);
  retarget::tools::AddPlotCommand(app, exit_code);
}
