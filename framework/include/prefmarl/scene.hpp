// What a component draws in pictures of its episodes (render.hpp, the label server's page), in
// world coordinates (m, y up): an environment its static scene (Environment::Scene(): the
// playing area, obstacles), an evaluator the regions its criterion judges against
// (Evaluator::Overlay()). The framework draws the shapes by role and knows nothing of any game
// or criterion.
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

}  // namespace prefmarl
