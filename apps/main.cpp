// foresight: the one command-line program. Thin: parses arguments and calls the modules.
#include "commands.hpp"

#include "foresight/models/data_files.hpp"

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  CLI::App app{"Foresight: retrieve a target object from packed clutter by planned pushes and a grasp"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "foresight " FORESIGHT_VERSION);
  // The data search path's first place (models/data_files.hpp), accepted before or after the subcommand.
  app.fallthrough();
  app.add_option_function<std::string>(
      "--data-dir", [](const std::string& dir) { foresight::models::SetDataDirFlag(dir); },
      "Folder holding config/ and scenarios/ (before $FORESIGHT_DATA_DIR, the install "
      "prefix and the build tree)");
  foresight::apps::RegisterCalibrate(app);
  foresight::apps::RegisterCalibrateCamera(app);
  foresight::apps::RegisterCameraBridge(app);
  foresight::apps::RegisterDemo(app);
  foresight::apps::RegisterPlan(app);
  foresight::apps::RegisterPerceive(app);
  foresight::apps::RegisterProfile(app);
  foresight::apps::RegisterSim(app);
  foresight::apps::RegisterRun(app);
  foresight::apps::RegisterSimHil(app);
  foresight::apps::RegisterReplay(app);
  foresight::apps::RegisterLog(app);
  foresight::apps::RegisterBench(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "foresight: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
