#include "prefmarl/core/scene.hpp"

#include <algorithm>
#include <cmath>

#include "prefmarl/core/error.hpp"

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

const EventMark* EpisodeStyle::MarkOf(const std::string& kind) const {
  const auto found = std::find_if(event_marks.begin(), event_marks.end(), [&](const EventMark& m) { return m.kind == kind; });
  return found == event_marks.end() ? nullptr : &*found;
}

std::string EpisodeStyle::AgentName(int agent, int num_learning) const {
  return (agent < num_learning ? learning_agent : other_agent) + " " + std::to_string(agent);
}

void ValidateStyle(const EpisodeStyle& style, const std::string& owner) {
  for (const std::string* name : {&style.learning_agent, &style.other_agent, &style.other_agents}) {
    if (name->empty()) throw Error(owner + ": the style names its agents with an empty word");
  }
  for (std::size_t k = 0; k < style.event_marks.size(); ++k) {
    const EventMark& mark = style.event_marks[k];
    const std::string& c = mark.colour;
    const bool hex = c.size() == 7 && c[0] == '#' && std::all_of(c.begin() + 1, c.end(), [](char d) {
                       return (d >= '0' && d <= '9') || (d >= 'a' && d <= 'f') || (d >= 'A' && d <= 'F');
                     });
    if (!hex) throw Error(owner + ": the mark of event kind '" + mark.kind + "' has colour '" + c + "'; expected #rrggbb");
    for (std::size_t j = 0; j < k; ++j) {
      if (style.event_marks[j].kind == mark.kind) throw Error(owner + ": event kind '" + mark.kind + "' has two marks");
    }
  }
}

}  // namespace prefmarl
