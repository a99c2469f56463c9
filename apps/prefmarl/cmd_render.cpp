// `prefmarl render`: draw one episode of an episode file as SVG, optionally with the verdicts and
// evidence of evaluators, optionally animated.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "labeling.hpp"
#include "prefmarl/episode_io.hpp"
#include "prefmarl/error.hpp"
#include "prefmarl/evaluator.hpp"
#include "prefmarl/output_file.hpp"
#include "prefmarl/plugin_loader.hpp"
#include "prefmarl/render.hpp"

namespace prefmarl::cli {
namespace {

struct RenderCommand {
  std::string episodes;
  int64_t index = 0;
  std::string out;
  std::vector<std::string> evaluators;
  std::vector<std::string> overrides;
  bool circle_given = false;
  RenderOptions options;
};

void Render(const RenderCommand& c) {
  if (c.options.seconds_per_step <= 0) {
    throw ConfigError("--seconds-per-step must be > 0, got " + std::to_string(c.options.seconds_per_step));
  }
  CheckOutputFile(c.out, FileKind::kSvg, {{"--episodes", c.episodes}});
  const EpisodeReader reader(c.episodes);
  const EpisodeRecord record = reader.Read(c.index);
  std::vector<LabelRecord> labels;
  RenderOptions options = c.options;
  for (const auto& name : c.evaluators) {
    const auto evaluator = MakeEvaluator(name, c.overrides, c.evaluators);
    labels.push_back(evaluator->Evaluate(record));
    // Draw the circle the verdicts were judged against, unless one was asked for.
    if (!c.circle_given && evaluator->ResolvedParams().Has("circle_radius")) {
      options.circle_radius = evaluator->ResolvedParams().GetDouble("circle_radius");
    }
  }
  WriteEpisodeSvg(c.out, record, labels, options);
  std::printf("wrote %s: episode %lld of %s (%s, %d steps)\n", c.out.c_str(), static_cast<long long>(record.id),
              c.episodes.c_str(), ToString(record.outcome), record.length);
}

const CommandRegistration kRender("render", [](CLI::App& app, const GlobalOptions&) {
  auto* cmd = app.add_subcommand("render", "Draw an episode of an episode file as SVG (tracks, kills, evidence)");
  auto c = std::make_shared<RenderCommand>();
  cmd->add_option("--episodes", c->episodes, "Episode file (.h5) written by rollout")->required();
  cmd->add_option("--index", c->index, "Episode index in the file (0-based)")->capture_default_str();
  cmd->add_option("--out", c->out, "SVG file to write")->required();
  cmd->add_option("--evaluator", c->evaluators, "Label the episode with this evaluator and overlay its evidence "
                                                "(repeatable)");
  cmd->add_option("--set", c->overrides, "Evaluator parameter, e.g. in_circle.circle_radius=850 (repeatable)");
  cmd->add_option("--circle-radius", c->options.circle_radius,
                  "Circle radius (m) to draw, <= 0 for none (default: in_circle's when it is named)")
      ->capture_default_str()
      ->each([c](const std::string&) { c->circle_given = true; });
  cmd->add_flag("--animate", c->options.animate, "Animate the agents along their tracks");
  cmd->add_option("--seconds-per-step", c->options.seconds_per_step, "Animation speed")->capture_default_str();
  cmd->callback([c] { Render(*c); });
});

}  // namespace
}  // namespace prefmarl::cli
