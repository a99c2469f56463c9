#include "prefmarl/scene.hpp"

#include <algorithm>
#include <cmath>

#include "prefmarl/error.hpp"

namespace prefmarl {

SceneShape SceneShape::Rectangle(Role role, std::string name, std::string title, double x, double y, double half_width,
                                 double half_height) {
  return {.role = role, .geometry = Geometry::kRectangle, .x = x, .y = y, .half_width = half_width,
          .half_height = half_height, .name = std::move(name), .title = std::move(title)};
}

SceneShape SceneShape::Circle(Role role, std::string name, std::string title, double x, double y, double radius) {
  return {.role = role, .geometry = Geometry::kCircle, .x = x, .y = y, .radius = radius, .name = std::move(name),
          .title = std::move(title)};
}

double SceneShape::Reach() const {
  const double w = geometry == Geometry::kRectangle ? half_width : radius;
  const double h = geometry == Geometry::kRectangle ? half_height : radius;
  return std::max(std::abs(x) + w, std::abs(y) + h);
}

const char* ToString(SceneShape::Role role) {
  switch (role) {
    case SceneShape::Role::kBoundary:
      return "boundary";
    case SceneShape::Role::kRegion:
      return "region";
    case SceneShape::Role::kObstacle:
      return "obstacle";
  }
  return "?";
}

nlohmann::ordered_json SceneShape::ToJson() const {
  nlohmann::ordered_json j = {{"role", ToString(role)},
                              {"shape", geometry == Geometry::kRectangle ? "rectangle" : "circle"},
                              {"name", name},
                              {"title", title},
                              {"x", x},
                              {"y", y}};
  if (geometry == Geometry::kRectangle) {
    j["half_width"] = half_width;
    j["half_height"] = half_height;
  } else {
    j["radius"] = radius;
  }
  return j;
}

void ValidateScene(const Scene& scene, const std::string& owner) {
  for (std::size_t k = 0; k < scene.size(); ++k) {
    const SceneShape& s = scene[k];
    const auto refuse = [&](const std::string& what) {
      throw Error(owner + ": scene shape " + std::to_string(k) + " ('" + s.name + "') " + what);
    };
    const bool name_ok = !s.name.empty() && std::all_of(s.name.begin(), s.name.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-';
    });
    if (!name_ok) refuse("has a name that is not lower-case letters, digits and '-'");
    if (!std::isfinite(s.x) || !std::isfinite(s.y)) refuse("has a centre that is not finite");
    const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
    if (s.geometry == SceneShape::Geometry::kRectangle && !(positive(s.half_width) && positive(s.half_height))) {
      refuse("is a rectangle whose half width and half height are not both finite and > 0");
    }
    if (s.geometry == SceneShape::Geometry::kCircle && !positive(s.radius)) {
      refuse("is a circle whose radius is not finite and > 0");
    }
  }
}

}  // namespace prefmarl
