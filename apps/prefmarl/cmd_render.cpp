// `prefmarl render`: draw one episode of an episode file as SVG, optionally with the verdicts,
// evidence and regions of evaluators, optionally animated. The environment that played the
// episode supplies its scene, each evaluator its overlay (scene.hpp).
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/episode_io.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/output_file.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/render.hpp"
#include "prefmarl/stages/labeling.hpp"

namespace prefmarl::cli {
namespace {

struct RenderCommand {
  std::string episodes;
  int64_t index = 0;
  std::string out;
  std::vector<std::string> evaluators;
  std::vector<std::string> overrides;
  RenderOptions options;
};

void Render(const RenderCommand& c) {
  if (c.options.seconds_per_step <= 0) {
    throw ConfigError("--seconds-per-step must be > 0, got " + std::to_string(c.options.seconds_per_step));
  }
  CheckOutputFile(c.out, FileKind::kSvg, {{"--episodes", c.episodes}});
  const EpisodeReader reader(c.episodes);
  const EpisodeRecord record = reader.Read(c.index);
  Scene scene = RecordedScene(LoadedRegistry(), record.environment, record.params_yaml);
  std::vector<LabelRecord> labels;
  for (const auto& name : c.evaluators) {
    const auto evaluator = CreateEvaluator(LoadedRegistry(), name, c.overrides, c.evaluators);
    labels.push_back(evaluator->Evaluate(record));
    // The regions the verdicts were judged against.
    for (SceneShape& shape : evaluator->Overlay()) scene.push_back(std::move(shape));
  }
  RenderOptions options = c.options;
  options.style = RecordedStyle(LoadedRegistry(), record.environment, record.params_yaml);
  WriteEpisodeSvg(c.out, record, scene, labels, options);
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
  cmd->add_option("--set", c->overrides, "Evaluator parameter <evaluator>.<parameter>=<value> (repeatable)")
      ->check(OverrideValidator());
  cmd->add_flag("--animate", c->options.animate, "Animate the agents along their tracks");
  cmd->add_option("--seconds-per-step", c->options.seconds_per_step, "Animation speed")->capture_default_str();
  cmd->callback([c] { Render(*c); });
});

}  // namespace
}  // namespace prefmarl::cli
