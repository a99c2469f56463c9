// SVG pictures of an episode, as in the paper's Fig. 4: the scene the components supply (the
// environment's playing area and obstacles, the criteria's regions: scene.hpp), each learning agent's
// track in its own colour, the other agents and the events; with
// the evidence of label records drawn on top (markers with tooltips, dashed lines between the
// agents involved), and poor agents' tracks dashed and named in the legend. Animated: the agents
// move along their tracks (SMIL animation, plays in any web browser), which is how a person
// watches an episode before labelling it.
#pragma once

#include <span>
#include <string>

#include "prefmarl/core/episode.hpp"
#include "prefmarl/core/labels.hpp"
#include "prefmarl/core/scene.hpp"

namespace prefmarl {

struct RenderOptions {
  // Agents move along their tracks, one step per `seconds_per_step`, looping.
  bool animate = false;
  double seconds_per_step = 0.1;
  // Width and height of the picture in pixels.
  int size_px = 900;
  // What the agents are called and how events are marked: the episode's environment's
  // (RecordedStyle(), environment.hpp), or the framework's words.
  EpisodeStyle style;
};

// The picture of `episode` as SVG text. `scene` is drawn beneath the tracks, boundaries first,
// then regions, then obstacles (within a role in the given order); typically
// RecordedScene(...) of the episode's environment (environment.hpp) followed by the Overlay() of
// each evaluator that made `labels`. The picture spans the boundaries, or the tracks when there
// is none, and every shape. Every label record's evidence is overlaid. Throws Error for an
// invalid scene (ValidateScene) or style (ValidateStyle) and FileError for an inconsistent record.
std::string RenderEpisodeSvg(const EpisodeRecord& episode, const Scene& scene, std::span<const LabelRecord> labels,
                             const RenderOptions& options);

// Writes RenderEpisodeSvg(...) to `path` atomically.
void WriteEpisodeSvg(const std::string& path, const EpisodeRecord& episode, const Scene& scene,
                     std::span<const LabelRecord> labels, const RenderOptions& options);

}  // namespace prefmarl
