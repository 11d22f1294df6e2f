// foresight replay FILE.mcap: the controller run again on a recorded run, in lockstep, checking
// that every CAN frame it sends and every plan it makes is the recorded one (rt/run_replay.hpp).
// Exit 0 when they all are; otherwise the first difference and exit 1.
#include "cli_util.hpp"
#include "commands.hpp"
#include "run_setup.hpp"

#include "foresight/rt/run_recorder.hpp"
#include "foresight/rt/run_replay.hpp"

#include <nlohmann/json.hpp>

#include <unistd.h>
#include <cstdio>
#include <cstdlib>

namespace foresight::apps {
namespace {

std::optional<double> OptionalNumber(const rt::McapMap& m, const char* key) {
  const auto it = m.find(key);
  if (it == m.end() || it->second.empty()) return std::nullopt;
  return std::stod(it->second);
}

// A scratch folder for the recorded configuration files, removed afterwards.
struct Scratch {
  std::filesystem::path path;
  Scratch() {
    std::string pattern = (std::filesystem::temp_directory_path() / "foresight-replay-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr)
      throw CommandError("replay: cannot make a scratch folder in " + std::filesystem::temp_directory_path().string());
    path = pattern;
  }
  ~Scratch() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
};

int Replay(const std::string& file) {
  rt::RunLog log;
  try {
    log = rt::ReadRunLog(file);
  } catch (const std::exception& e) {
    throw CommandError(std::string("replay: ") + e.what());
  }
  if (log.damage) std::printf("replay: %s; replaying what precedes it\n", log.damage->message.c_str());
  if (log.run.count("lockstep") && log.run.at("lockstep") != "1") {
    std::printf(
        "replay: recorded on the wall clock: replayed in order, exact only up to the first timing difference\n");
  }
  const Scratch scratch;
  rt::RobotConfig config = ConfigFromFiles(log.config, scratch.path);
  RunOverrides o;
  o.budget_ms = OptionalNumber(log.run, "budget_ms");
  if (const auto t = OptionalNumber(log.run, "threads")) o.threads = static_cast<int>(*t);
  if (const auto i = OptionalNumber(log.run, "iterations")) o.iterations = static_cast<std::int64_t>(*i);
  o.trial = static_cast<int>(OptionalNumber(log.run, "trial").value_or(0));
  const RunPlanner run = PrepareRun(&config, o);

  std::printf("replay: %s: %zu sent and %zu received CAN entries, %zu observations, %zu decisions\n", file.c_str(),
              log.sent.size(), log.received.size(), log.observations.size(), log.decisions.size());
  const rt::ReplayResult r = rt::Replay(log, config.controller, run.planner.get());
  if (r.divergence) {
    std::printf("replay: first difference at %.6f s on %s\n  recorded: %s\n  replayed: %s\n",
                1e-9 * static_cast<double>(r.divergence->t_ns), r.divergence->channel.c_str(),
                r.divergence->expected.c_str(), r.divergence->actual.c_str());
    return 1;
  }
  if (!r.identical()) {
    std::printf("replay: %s\n", !r.stopped.empty()
                                    ? r.stopped.c_str()
                                    : ("the controller finished with recorded entries left over: " + r.unused).c_str());
    return 1;
  }
  std::printf("replay: identical: %zu CAN frames sent, %zu plans made again (%zu taken from the log)%s\n",
              r.frames_checked, r.plans_checked, r.decisions_used - r.plans_checked,
              r.damaged_log ? ", up to the damage" : "");
  return 0;
}

}  // namespace

void RegisterReplay(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  CLI::App* sub = app.add_subcommand("replay",
                                     "Re-run the controller on a run recorded with foresight run --record, in "
                                     "lockstep, and check that every CAN frame sent and every plan is the same");
  sub->add_option("file", *file, "The run log (MCAP)")->required()->check(CLI::ExistingFile);
  sub->callback([file]() {
    const int status = Replay(*file);
    std::fflush(stdout);
    if (status != 0) std::exit(status);
  });
}

}  // namespace foresight::apps
