// Subcommands of the foresight program. Each Register* adds its subcommand to the app; the
// callback runs the command and throws CommandError (or any std::exception) on failure.
#pragma once

#include <CLI/CLI.hpp>

#include <stdexcept>

namespace foresight::apps {

class CommandError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

void RegisterCalibrate(CLI::App& app);
void RegisterCalibrateCamera(CLI::App& app);
void RegisterCameraBridge(CLI::App& app);
void RegisterDemo(CLI::App& app);
void RegisterPlan(CLI::App& app);
void RegisterPerceive(CLI::App& app);
void RegisterProfile(CLI::App& app);
void RegisterSim(CLI::App& app);
void RegisterRun(CLI::App& app);
void RegisterSimHil(CLI::App& app);
void RegisterBenchHil(CLI::App& bench);
void RegisterBenchFaults(CLI::App& bench);
void RegisterBenchSoak(CLI::App& bench);
void RegisterReplay(CLI::App& app);
void RegisterLog(CLI::App& app);
void RegisterBench(CLI::App& app);
void RegisterBenchCan(CLI::App& bench);
void RegisterBenchModel(CLI::App& bench);
void RegisterBenchRetrieval(CLI::App& bench);
void RegisterBenchPerception(CLI::App& bench);
void RegisterBenchRt(CLI::App& bench);

}  // namespace foresight::apps
