// SVG rendering of an episode: the scene of Fig. 4 (the game's square and island, InCircle's
// circle, each supplied by its plugin), the evidence overlay of hand-made label records, the poor
// agents' style and legend, and the animated replay.

#include <gtest/gtest.h>

#include "prefmarl/core/environment.hpp"
#include "prefmarl/core/error.hpp"
#include "prefmarl/core/evaluator.hpp"
#include "prefmarl/core/plugin_loader.hpp"
#include "prefmarl/core/render.hpp"
#include "prefmarl/core/svg.hpp"
#include "support/golden.hpp"

namespace prefmarl::testing {
namespace {

bool Contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::string Num(double v) { return SvgNumber(v); }

EpisodeRecord GoldenWithParams() {
  EpisodeRecord r = GoldenEpisodes().at(16).record;  // random actions: an island collision, kills
  r.params_yaml = "area_half_width: 1700\nisland_radius: 120\n";
  return r;
}

// The scene of the record's environment, then InCircle's circle of `circle_radius`.
Scene SceneWithCircle(const EpisodeRecord& r, const std::string& circle_radius = "700") {
  Scene scene = RecordedScene(LoadedRegistry(), r.environment, r.params_yaml);
  const auto in_circle = LoadedRegistry().Create<Evaluator>("in_circle", YAML::Load("{circle_radius: " + circle_radius + "}"));
  for (SceneShape& shape : in_circle->Overlay()) scene.push_back(std::move(shape));
  return scene;
}

// The options that draw the record as its environment styles it (pursuers, evaders, the game's marks).
RenderOptions Styled(const EpisodeRecord& r) {
  RenderOptions options;
  options.style = RecordedStyle(LoadedRegistry(), r.environment, r.params_yaml);
  return options;
}

TEST(Render, DrawsTheSceneTracksKillsAndCollisions) {
  const EpisodeRecord r = GoldenWithParams();
  const std::string svg = RenderEpisodeSvg(r, SceneWithCircle(r), {}, Styled(r));
  EXPECT_TRUE(Contains(svg, "<svg xmlns=\"http://www.w3.org/2000/svg\""));
  EXPECT_TRUE(Contains(svg, "class=\"island\" cx=\"0\" cy=\"0\" r=\"120\""));
  EXPECT_TRUE(Contains(svg, "class=\"in-circle\" cx=\"0\" cy=\"0\" r=\"700\""));
  EXPECT_TRUE(Contains(svg, "class=\"area\" x=\"-1700\""));
  EXPECT_TRUE(Contains(svg, "pursuer 0 hit the island on step 7"));
  EXPECT_TRUE(Contains(svg, "evader 5 killed on step 62 by pursuer(s) 3"));
  EXPECT_TRUE(Contains(svg, "evader 7 reached the island on step 98"));
  // One track per agent; the pursuers' in their own colours.
  std::size_t polylines = 0;
  for (std::size_t at = svg.find("<polyline"); at != std::string::npos; at = svg.find("<polyline", at + 1)) ++polylines;
  EXPECT_EQ(polylines, 10u);
  EXPECT_TRUE(Contains(svg, "stroke=\"#2ca02c\""));
  EXPECT_TRUE(Contains(svg, "stroke=\"#d62728\""));
  EXPECT_FALSE(Contains(svg, "<animate"));
  EXPECT_FALSE(Contains(svg, "class=\"poor\""));
  // The game's scene alone has no circle; a larger one widens the picture.
  const std::string game_only = RenderEpisodeSvg(r, RecordedScene(LoadedRegistry(), r.environment, r.params_yaml), {}, {});
  EXPECT_FALSE(Contains(game_only, "in-circle"));
  EXPECT_TRUE(Contains(game_only, "class=\"island\" cx=\"0\" cy=\"0\" r=\"120\""));
  const std::string wide = RenderEpisodeSvg(r, SceneWithCircle(r, "2500"), {}, {});
  EXPECT_TRUE(Contains(wide, "viewBox=\"" + Num(-2500 * 1.12) + " "));
  // Without a boundary the picture is fitted to the tracks.
  EXPECT_FALSE(Contains(RenderEpisodeSvg(r, {}, {}, {}), "class=\"area\""));
}

TEST(Render, RefusesAnInvalidScene) {
  const EpisodeRecord r = GoldenWithParams();
  Scene scene = {SceneShape::Circle(SceneShape::Role::kObstacle, "rock", "rock", 0.0, 0.0, -5.0)};
  try {
    RenderEpisodeSvg(r, scene, {}, {});
    FAIL() << "a circle of radius -5 was drawn";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene shape 0 ('rock') is a circle whose radius is not finite and > 0"),
              std::string::npos)
        << e.what();
  }
  scene = {SceneShape::Rectangle(SceneShape::Role::kBoundary, "Big Area", "area", 0.0, 0.0, 10.0, 10.0)};
  EXPECT_THROW(RenderEpisodeSvg(r, scene, {}, {}), Error);
}

TEST(Render, OverlaysEvidenceAndMarksPoorAgents) {
  const EpisodeRecord r = GoldenWithParams();
  LabelRecord label;
  label.criterion = "crossing";
  label.agents.resize(5);
  label.agents[1].verdict = Verdict::kPoor;
  Evidence crossing;
  crossing.kind = "crossing";
  crossing.step = 10;
  crossing.other = 2;
  crossing.x = 123.0;
  crossing.y = -45.0;
  label.agents[1].evidence.push_back(crossing);
  Evidence no_point;
  no_point.kind = "assigned";
  no_point.step = 3;
  label.agents[4].evidence.push_back(no_point);
  const std::string svg = RenderEpisodeSvg(r, SceneWithCircle(r), std::vector<LabelRecord>{label}, Styled(r));
  // A marker at the evidence point (its first vertex straight above it) with the tooltip.
  const std::string marker = "<title>pursuer 1: crossing step 10</title><polygon";
  const std::size_t at = svg.find(marker);
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(svg.substr(svg.find("points=\"", at), 12), "points=\"123,");
  // The dashed link joins pursuers 1 and 2 where they were in state 10.
  const std::size_t a = r.StateIndex(10, 1), b = r.StateIndex(10, 2);
  EXPECT_TRUE(Contains(svg, "class=\"evidence-link\" x1=\"" + Num(r.x[a]) + "\" y1=\"" + Num(-r.y[a]) + "\" x2=\"" +
                                Num(r.x[b]) + "\" y2=\"" + Num(-r.y[b]) + "\""));
  // Evidence without a point draws no marker.
  EXPECT_FALSE(Contains(svg, "pursuer 4: assigned step 3</title><polygon"));
  EXPECT_TRUE(Contains(svg, "class=\"poor\""));
  EXPECT_TRUE(Contains(svg, "pursuer 1: poor (crossing)"));
  EXPECT_TRUE(Contains(svg, "pursuer 0: good"));
}

// Without the environment's style the framework's words name the agents and every event is a
// grey cross titled with its kind; a style with a bad colour is refused.
TEST(Render, WithoutAStyleAgentsAreAgentsAndEventsGreyCrossesOfTheirKind) {
  const EpisodeRecord r = GoldenWithParams();
  const std::string svg = RenderEpisodeSvg(r, SceneWithCircle(r), {}, RenderOptions{});
  EXPECT_TRUE(Contains(svg, "agent 0 island_collision on step 7")) << "the kind's name, not the game's words";
  EXPECT_TRUE(Contains(svg, "other agent 5 evader_killed on step 62 with 3"));
  EXPECT_TRUE(Contains(svg, "dashed grey: other agents"));
  EXPECT_FALSE(Contains(svg, "pursuer"));
  EXPECT_FALSE(Contains(svg, "#c00000")) << "no game's mark without its style";
  RenderOptions bad = Styled(r);
  bad.style.event_marks[0].colour = "red";
  try {
    RenderEpisodeSvg(r, SceneWithCircle(r), {}, bad);
    ADD_FAILURE() << "a colour that is not #rrggbb was drawn";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("render: the mark of event kind 'evader_killed' has colour 'red'; expected #rrggbb"),
              std::string::npos)
        << e.what();
  }
}

TEST(Render, AnimatesEveryAgentAlongItsTrack) {
  const EpisodeRecord r = GoldenWithParams();
  RenderOptions options;
  options.animate = true;
  options.seconds_per_step = 0.05;
  const std::string svg = RenderEpisodeSvg(r, SceneWithCircle(r), {}, options);
  std::size_t animated = 0;
  for (std::size_t at = svg.find("attributeName=\"cx\""); at != std::string::npos;
       at = svg.find("attributeName=\"cx\"", at + 1)) {
    ++animated;
  }
  EXPECT_EQ(animated, 10u);
  EXPECT_TRUE(Contains(svg, "dur=\"" + Num((r.length + 1) * 0.05) + "s\""));
  // Agent 0's x values run through every state, starting at state 0.
  EXPECT_TRUE(Contains(svg, "values=\"" + Num(r.x[r.StateIndex(0, 0)]) + ";" + Num(r.x[r.StateIndex(1, 0)]) + ";"));
}

}  // namespace
}  // namespace prefmarl::testing
