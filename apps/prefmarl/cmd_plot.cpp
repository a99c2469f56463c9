// `prefmarl plot --csv FILE.csv --x COLUMN --y COLUMN ... --out FILE.svg`: a line plot of columns
// of a CSV file with a header row, e.g. a run's metrics.csv.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "prefmarl/core/config.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/plot.hpp"

namespace prefmarl::cli {
namespace {

struct PlotCommand {
  std::string csv, x = "env_steps", out;
  std::vector<std::string> ys;
  ChartOptions chart;
};

const CommandRegistration kPlot("plot", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("plot", "Line plot (SVG) of columns of a CSV file, e.g. a run's metrics.csv");
  auto c = std::make_shared<PlotCommand>();
  cmd->add_option("--csv", c->csv, "CSV file with a header row")->required();
  cmd->add_option("--x", c->x, "Column of the x axis")->capture_default_str();
  cmd->add_option("--y", c->ys, "Column to plot (repeatable)")->required();
  cmd->add_option("--title", c->chart.title, "Title");
  cmd->add_option("--out", c->out, "SVG file to write")->required();
  cmd->callback([c] {
    ChartOptions chart = c->chart;
    chart.x_label = c->x;
    CheckOutputFile(c->out, FileKind::kSvg, {{"--csv", c->csv}});
    WriteFileAtomically(c->out, CsvLinePlotSvg(c->csv, c->x, c->ys, chart));
    std::printf("wrote %s\n", c->out.c_str());
  });
});

}  // namespace
}  // namespace prefmarl::cli
