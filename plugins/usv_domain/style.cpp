#include "usv_domain/style.hpp"

namespace prefmarl::usv {

EpisodeStyle Style() {
  using Glyph = EventMark::Glyph;
  EpisodeStyle style;
  style.learning_agent = "pursuer";
  style.other_agent = "evader";
  style.other_agents = "evaders";
  style.event_marks = {
      {"evader_killed", Glyph::kCross, "#c00000", "{agent} killed on step {step} by pursuer(s) {others}", ""},
      {"pursuer_killed", Glyph::kCross, "#000000", "{agent} killed on step {step} by evader(s) {others}", ""},
      {"island_collision", Glyph::kRingedCross, "#000000", "{agent} hit the island on step {step}", "{agent} wrecked on step {step}"},
      {"boundary_exit", Glyph::kRingedCross, "#000000", "{agent} left the operating square on step {step}",
       "{agent} wrecked on step {step}"},
      {"arrival", Glyph::kTriangle, "#c00000", "{agent} reached the island on step {step}", ""},
  };
  return style;
}

}  // namespace prefmarl::usv
