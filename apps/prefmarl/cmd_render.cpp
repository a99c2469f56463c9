// `prefmarl render`: draw one episode of an episode file as SVG, optionally with the verdicts and
// evidence of evaluators, optionally animated.
#include <cstdio>
#include <memory>

#include "commands.hpp"
#include "prefmarl/episode_io.hpp"
#include "prefmarl/error.hpp"
#include "prefmarl/evaluator.hpp"
#include "prefmarl/plugin_loader.hpp"
#include "prefmarl/render.hpp"

namespace prefmarl::cli {
namespace {

struct RenderCommand {
  std::string episodes;
  int64_t index = 0;
  std::string out;
  std::vector<std::string> evaluators;
  RenderOptions options;
};

void Render(const RenderCommand& c) {
  if (c.options.seconds_per_step <= 0) {
    throw ConfigError("--seconds-per-step must be > 0, got " + std::to_string(c.options.seconds_per_step));
  }
  const EpisodeReader reader(c.episodes);
  const EpisodeRecord record = reader.Read(c.index);
  std::vector<LabelRecord> labels;
  for (const auto& name : c.evaluators) {
    labels.push_back(LoadedRegistry().Create<Evaluator>(name)->Evaluate(record));
  }
  WriteEpisodeSvg(c.out, record, labels, c.options);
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
  cmd->add_option("--circle-radius", c->options.circle_radius, "InCircle circle radius (m), <= 0 for none")
      ->capture_default_str();
  cmd->add_flag("--animate", c->options.animate, "Animate the agents along their tracks");
  cmd->add_option("--seconds-per-step", c->options.seconds_per_step, "Animation speed")->capture_default_str();
  cmd->callback([c] { Render(*c); });
});

}  // namespace
}  // namespace prefmarl::cli
