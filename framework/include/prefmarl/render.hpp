// SVG pictures of an episode, as in the paper's Fig. 4: the operating square, the island, the
// InCircle circle, each pursuer's track in its own colour, the evaders, kills and collisions; with
// the evidence of label records drawn on top (markers with tooltips, dashed lines between the
// agents involved), and poor agents' tracks dashed and named in the legend. Animated: the agents
// move along their tracks (SMIL animation, plays in any web browser), which is how a person
// watches an episode before labelling it.
#pragma once

#include <span>
#include <string>

#include "prefmarl/episode.hpp"
#include "prefmarl/labels.hpp"

namespace prefmarl {

struct RenderOptions {
  // Radius (m) of the designated circle of the InCircle criterion, centred at the origin; <= 0
  // draws none.
  double circle_radius = 700.0;
  // Agents move along their tracks, one step per `seconds_per_step`, looping.
  bool animate = false;
  double seconds_per_step = 0.1;
  // Width and height of the picture in pixels.
  int size_px = 900;
};

// The picture of `episode` as SVG text. The operating square and the island come from the
// record's parameters (area_half_width, island_radius) when present; otherwise the picture is
// fitted to the tracks and no island is drawn. Every label record's evidence is overlaid.
std::string RenderEpisodeSvg(const EpisodeRecord& episode, std::span<const LabelRecord> labels,
                             const RenderOptions& options);

// Writes RenderEpisodeSvg(...) to `path` atomically.
void WriteEpisodeSvg(const std::string& path, const EpisodeRecord& episode, std::span<const LabelRecord> labels,
                     const RenderOptions& options);

}  // namespace prefmarl
