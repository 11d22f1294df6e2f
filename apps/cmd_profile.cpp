// foresight profile DIR: the latency table of a run (DIR/latency.json, written by the
// controller's latency recorder) as Markdown on stdout, and its histograms as DIR/latency.png.
#include "commands.hpp"
#include "latency_plot.hpp"

#include "foresight/rt/latency_report.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

namespace foresight::apps {
namespace {

struct ProfileOptions {
  std::string dir;
  bool no_plot = false;
};

void RunProfile(const ProfileOptions& opt) {
  const std::filesystem::path dir(opt.dir);
  const rt::LatencyReport report = rt::ReadLatencyJson(dir / "latency.json");
  std::fputs(rt::LatencyMarkdown(report).c_str(), stdout);
  if (opt.no_plot) return;
  const std::filesystem::path png = dir / "latency.png";
  WriteLatencyPlot(report, png);
  std::printf("\nwrote %s\n", png.string().c_str());
}

}  // namespace

void RegisterProfile(CLI::App& app) {
  auto opt = std::make_shared<ProfileOptions>();
  CLI::App* sub = app.add_subcommand("profile",
                                     "Print a run's latency table (DIR/latency.json) as Markdown and draw its "
                                     "histograms as DIR/latency.png");
  sub->add_option("DIR", opt->dir, "Run folder holding latency.json")->required();
  sub->add_flag("--no-plot", opt->no_plot, "Print the table only; do not write latency.png");
  sub->callback([opt]() { RunProfile(*opt); });
}

}  // namespace foresight::apps
