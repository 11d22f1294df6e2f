// foresight profile DIR: the latency table of a run (DIR/latency.json, written by the
// controller's latency recorder) as Markdown on stdout, and its histograms as DIR/latency.png.
#include "commands.hpp"
#include "latency_plot.hpp"
#include "trace_picture.hpp"

#include "foresight/rt/latency_report.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace foresight::apps {
namespace {

struct ProfileOptions {
  std::string dir;
  bool no_plot = false;
  bool timeline = false;
  std::vector<double> window_ms;
};

void RunProfile(const ProfileOptions& opt) {
  const std::filesystem::path dir(opt.dir);
  const rt::LatencyReport report = rt::ReadLatencyJson(dir / "latency.json");
  std::fputs(rt::LatencyMarkdown(report).c_str(), stdout);
  if (opt.no_plot) return;
  const std::filesystem::path png = dir / "latency.png";
  WriteLatencyPlot(report, png);
  std::printf("\nwrote %s\n", png.string().c_str());
  if (!opt.timeline) return;
  // DIR/trace.json as a picture: one track per thread.
  std::optional<double> from, to;
  if (opt.window_ms.size() == 2) from = opt.window_ms[0], to = opt.window_ms[1];
  const std::filesystem::path picture = dir / "trace.png";
  if (!cv::imwrite(picture.string(), DrawTrace(dir / "trace.json", from, to)))
    throw CommandError("profile: cannot write " + picture.string());
  std::printf("wrote %s\n", picture.string().c_str());
}

}  // namespace

void RegisterProfile(CLI::App& app) {
  auto opt = std::make_shared<ProfileOptions>();
  CLI::App* sub = app.add_subcommand("profile",
                                     "Print a run's latency table (DIR/latency.json) as Markdown and draw its "
                                     "histograms as DIR/latency.png");
  sub->add_option("DIR", opt->dir, "Run folder holding latency.json")->required();
  sub->add_flag("--no-plot", opt->no_plot, "Print the table only; do not write latency.png");
  sub->add_flag("--timeline", opt->timeline, "Also draw DIR/trace.json as DIR/trace.png (one track per thread)");
  sub->add_option("--window-ms", opt->window_ms, "With --timeline: FROM TO, ms from the trace's first event")
      ->expected(2);
  sub->callback([opt]() { RunProfile(*opt); });
}

}  // namespace foresight::apps
