// foresight bench can: per-cycle CAN-side cost for the default 7 drives and the bus budget.
#include "cli_util.hpp"
#include "commands.hpp"

#include "foresight/bench/can_bench.hpp"

#include <cstdio>
#include <memory>

namespace foresight::apps {

void RegisterBenchCan(CLI::App& bench) {
  struct Options {
    bench::CanBenchOptions bench;
    std::string json;
  };
  auto opt = std::make_shared<Options>();
  CLI::App* sub = bench.add_subcommand("can",
                                       "CAN drivers: cost per control cycle (encode, decode, state machines, "
                                       "motion) for 7 drives, and the default configuration's bus load");
  sub->add_option("--config", opt->bench.config_path, "Device configuration (YAML); default config/drives.yaml");
  sub->add_option("--cycles", opt->bench.cycles, "Control cycles to time")
      ->check(CLI::Range(100, 10'000'000))
      ->capture_default_str();
  sub->add_option("--json", opt->json, "Write the report here");
  sub->callback([opt]() {
    std::printf("bench can: %d control cycles against the drive emulators on a virtual bus\n", opt->bench.cycles);
    const nlohmann::json report = bench::RunCanBench(opt->bench);
    for (const auto& [key, value] : report.items()) std::printf("  %-28s %s\n", key.c_str(), value.dump().c_str());
    if (!opt->json.empty()) {
      WriteJson(opt->json, report);
      std::printf("wrote %s\n", opt->json.c_str());
    }
  });
}

}  // namespace foresight::apps
