// What a component draws in pictures of its episodes (render.hpp, the label server's page), in
// world coordinates (m, y up): an environment its static scene (Environment::StaticScene(): the
// playing area, obstacles) and its style (Environment::Style(): what its agents are called, how
// its events are marked), an evaluator the regions its criterion judges against
// (Evaluator::Overlay()). The framework draws the shapes by role and the marks by glyph and knows
// nothing of any game or criterion.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace prefmarl {

struct SceneShape {
  enum class Role {
    kBoundary,  // the playing area: filled white, outlined; a picture is fitted to it
    kRegion,    // a criterion's region: a dashed outline, drawn over the boundary
    kObstacle,  // something agents must avoid: filled, drawn over regions
  };
  enum class Geometry { kRectangle, kCircle };

  Role role = Role::kBoundary;
  Geometry geometry = Geometry::kCircle;
  double x = 0.0, y = 0.0;  // centre, m
  // Rectangle: half its width and half its height (m, > 0); circle: radius (m, > 0).
  double half_width = 0.0, half_height = 0.0;
  double radius = 0.0;
  // A short name, the shape's class in SVG: lower-case letters, digits and '-' ("obstacle-1").
  std::string name;
  // Its tooltip, e.g. "operating square".
  std::string title;

  static SceneShape Rectangle(Role role, std::string name, std::string title, double x, double y, double half_width,
                              double half_height);
  static SceneShape Circle(Role role, std::string name, std::string title, double x, double y, double radius);

  // Largest |x| or |y| the shape reaches, m.
  double Reach() const;
  // {"role": "boundary"|"region"|"obstacle", "shape": "rectangle"|"circle", "name", "title",
  //  "x", "y", and "half_width", "half_height" or "radius"}: what the label server's page draws.
  nlohmann::ordered_json ToJson() const;
};

// Shapes in drawing order within a role (roles are drawn boundary, region, obstacle).
using Scene = std::vector<SceneShape>;

const char* ToString(SceneShape::Role role);  // "boundary", "region", "obstacle"

// Throws Error naming `owner` ("environment 'my_game'"), the shape and the problem for a
// size that is not a finite positive number, a centre that is not finite, or a name that is
// empty or has other characters than lower-case letters, digits and '-'.
void ValidateScene(const Scene& scene, const std::string& owner);

// How pictures mark an event of one kind at the agent it happened to.
struct EventMark {
  enum class Glyph {
    kCross,        // an X
    kRingedCross,  // a ring around a smaller X (a wreck)
    kTriangle,     // a filled triangle, pointing up
  };
  std::string kind;  // one of the environment's event kinds
  Glyph glyph = Glyph::kCross;
  std::string colour = "#777777";  // "#rrggbb"
  // Tooltips, with "{agent}" (the agent's name, e.g. "agent 2"), "{others}" (the agents the
  // event lists, "0, 3") and "{step}" replaced; `inner_title` is the inner X's of kRingedCross.
  std::string title, inner_title;
};

// How pictures of an environment's episodes name its agents and mark its events
// (Environment::Style()): the framework's words are "agent" and "other agent".
struct EpisodeStyle {
  std::string learning_agent = "agent";       // learning agent i is "<learning_agent> i"
  std::string other_agent = "other agent";    // agent j >= P is "<other_agent> j"
  std::string other_agents = "other agents";  // the legend's name of their dashed grey tracks
  // Kinds without a mark are drawn as a grey X titled "{agent} <kind> on step {step} with {others}".
  std::vector<EventMark> event_marks;

  const EventMark* MarkOf(const std::string& kind) const;
  // "<learning_agent> i" or "<other_agent> i" of an episode with `num_learning` learning agents.
  std::string AgentName(int agent, int num_learning) const;
};

// Throws Error naming `owner` for an empty name, a colour that is not #rrggbb or two marks of
// one kind.
void ValidateStyle(const EpisodeStyle& style, const std::string& owner);

}  // namespace prefmarl
