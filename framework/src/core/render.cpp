#include "prefmarl/core/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/svg.hpp"

namespace prefmarl {
namespace {

// Learning agents' colours in the order of the paper's Fig. 4 (green, orange, sky blue, yellow, red),
// then more for larger swarms.
constexpr const char* kPalette[] = {"#2ca02c", "#ff7f0e", "#56b4e9", "#e6c700", "#d62728",
                                    "#9467bd", "#8c564b", "#e377c2", "#17becf", "#7f7f7f"};
constexpr int kPaletteSize = sizeof(kPalette) / sizeof(kPalette[0]);
constexpr const char* kOtherColour = "#444444";

// SVG y grows downwards: world y is negated when written.
struct Canvas {
  std::ostringstream out;
  double unit = 1.0;  // metres per pixel, for line widths and fonts
  std::string Point(double x, double y) const { return SvgNumber(x) + "," + SvgNumber(-y); }
};

// Last state in which `agent` is drawn: the state it died in, or the final state.
int LastState(const EpisodeRecord& r, int agent) {
  for (int t = 1; t <= r.length; ++t) {
    if (!r.alive[r.StateIndex(t, agent)] && r.alive[r.StateIndex(t - 1, agent)]) return t;
  }
  return r.length;
}

void Track(Canvas& c, const EpisodeRecord& r, int agent, const std::string& colour, double width,
           const std::string& extra) {
  c.out << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"" << SvgNumber(width) << "\"" << extra
        << " points=\"";
  const int last = LastState(r, agent);
  for (int t = 0; t <= last; ++t) {
    const std::size_t k = r.StateIndex(t, agent);
    c.out << c.Point(r.x[k], r.y[k]) << (t < last ? " " : "");
  }
  c.out << "\"/>\n";
}

void Cross(Canvas& c, double x, double y, double size, const std::string& colour, const std::string& title) {
  c.out << "<g stroke=\"" << colour << "\" stroke-width=\"" << SvgNumber(size / 3) << "\"><title>" << SvgEscape(title)
        << "</title><line x1=\"" << SvgNumber(x - size) << "\" y1=\"" << SvgNumber(-y - size) << "\" x2=\"" << SvgNumber(x + size)
        << "\" y2=\"" << SvgNumber(-y + size) << "\"/><line x1=\"" << SvgNumber(x - size) << "\" y1=\"" << SvgNumber(-y + size)
        << "\" x2=\"" << SvgNumber(x + size) << "\" y2=\"" << SvgNumber(-y - size) << "\"/></g>\n";
}

std::string List(const std::vector<int32_t>& agents) {
  std::string text;
  for (int a : agents) text += (text.empty() ? "" : ", ") + std::to_string(a);
  return text;
}

// `text` with {agent}, {others} and {step} replaced.
std::string Filled(std::string text, const std::string& agent, const std::string& others, int step) {
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"{agent}", agent}, {"{others}", others},
                                   {"{step}", std::to_string(step)}}) {
    for (std::size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + value.size())) {
      text.replace(at, key.size(), value);
    }
  }
  return text;
}

// Each event as the environment's style marks its kind; a kind without a mark is a grey cross
// titled with the kind.
void EventMarkers(Canvas& c, const EpisodeRecord& r, const EpisodeStyle& style, double size) {
  for (const Event& ev : r.events) {
    const int t = std::clamp(ev.step, 0, r.length);
    const std::size_t k = r.StateIndex(t, ev.agent);
    const double x = r.x[k], y = r.y[k];
    const std::string agent = style.AgentName(ev.agent, r.num_learning), others = List(ev.others);
    const std::string& kind = r.KindName(ev);
    const EventMark* mark = style.MarkOf(kind);
    if (mark == nullptr) {
      Cross(c, x, y, size, "#777777",
            agent + " " + kind + " on step " + std::to_string(ev.step) + (ev.others.empty() ? "" : " with " + others));
      continue;
    }
    const std::string title = Filled(mark->title, agent, others, ev.step);
    switch (mark->glyph) {
      case EventMark::Glyph::kCross:
        Cross(c, x, y, size, mark->colour, title);
        break;
      case EventMark::Glyph::kRingedCross:
        c.out << "<g><title>" << SvgEscape(title) << "</title><circle cx=\"" << SvgNumber(x) << "\" cy=\"" << SvgNumber(-y)
              << "\" r=\"" << SvgNumber(size * 1.2) << "\" fill=\"none\" stroke=\"" << mark->colour << "\" stroke-width=\""
              << SvgNumber(size / 3) << "\"/></g>\n";
        Cross(c, x, y, size * 0.8, mark->colour, Filled(mark->inner_title, agent, others, ev.step));
        break;
      case EventMark::Glyph::kTriangle:
        c.out << "<g><title>" << SvgEscape(title) << "</title><polygon fill=\"" << mark->colour << "\" points=\""
              << c.Point(x, y + size * 1.5) << " " << c.Point(x - size * 1.3, y - size) << " "
              << c.Point(x + size * 1.3, y - size) << "\"/></g>\n";
        break;
    }
  }
}

void EvidenceOverlay(Canvas& c, const EpisodeRecord& r, const EpisodeStyle& style, const LabelRecord& label, double size) {
  for (std::size_t i = 0; i < label.agents.size(); ++i) {
    const std::string colour = kPalette[i % kPaletteSize];
    for (const auto& ev : label.agents[i].evidence) {
      std::string title = style.AgentName(static_cast<int>(i), r.num_learning) + ": " + ev.kind;
      if (ev.step >= 0) title += " step " + std::to_string(ev.step);
      if (ev.step >= 0 && ev.other >= 0 && ev.other < r.num_agents && static_cast<int>(i) < r.num_agents) {
        const int t = std::min(ev.step, r.length);
        const std::size_t a = r.StateIndex(t, static_cast<int>(i)), b = r.StateIndex(t, ev.other);
        c.out << "<line class=\"evidence-link\" x1=\"" << SvgNumber(r.x[a]) << "\" y1=\"" << SvgNumber(-r.y[a]) << "\" x2=\""
              << SvgNumber(r.x[b]) << "\" y2=\"" << SvgNumber(-r.y[b]) << "\" stroke=\"" << colour << "\" stroke-width=\""
              << SvgNumber(size / 3) << "\" stroke-dasharray=\"" << SvgNumber(size) << "," << SvgNumber(size * 0.7) << "\"><title>"
              << SvgEscape(title + " with " + style.AgentName(ev.other, r.num_learning) + " (" + label.criterion + ")")
              << "</title></line>\n";
      }
      if (std::isfinite(ev.x) && std::isfinite(ev.y)) {
        c.out << "<g class=\"evidence\"><title>" << SvgEscape(title) << "</title><polygon fill=\"" << colour
              << "\" stroke=\"#000000\" stroke-width=\"" << SvgNumber(size / 5) << "\" points=\""
              << c.Point(ev.x, ev.y + size) << " " << c.Point(ev.x + size, ev.y) << " " << c.Point(ev.x, ev.y - size)
              << " " << c.Point(ev.x - size, ev.y) << "\"/></g>\n";
      }
    }
  }
}

// One shape of the scene, styled by its role: the boundary white and outlined, a region as a
// dashed outline, an obstacle filled.
void Shape(Canvas& c, const SceneShape& shape) {
  std::string style;
  switch (shape.role) {
    case SceneShape::Role::kBoundary:
      style = "fill=\"#ffffff\" stroke=\"#000000\" stroke-width=\"" + SvgNumber(c.unit * 1.5) + "\"";
      break;
    case SceneShape::Role::kRegion:
      style = "fill=\"none\" stroke=\"#2b8a3e\" stroke-width=\"" + SvgNumber(c.unit * 1.5) + "\" stroke-dasharray=\"" +
              SvgNumber(10 * c.unit) + "," + SvgNumber(6 * c.unit) + "\"";
      break;
    case SceneShape::Role::kObstacle:
      style = "fill=\"#d2b48c\" stroke=\"#8b5a2b\" stroke-width=\"" + SvgNumber(c.unit) + "\"";
      break;
  }
  const std::string title = "<title>" + SvgEscape(shape.title) + "</title>";
  if (shape.geometry == SceneShape::Geometry::kRectangle) {
    c.out << "<rect class=\"" << shape.name << "\" x=\"" << SvgNumber(shape.x - shape.half_width) << "\" y=\""
          << SvgNumber(-(shape.y + shape.half_height)) << "\" width=\"" << SvgNumber(2 * shape.half_width) << "\" height=\""
          << SvgNumber(2 * shape.half_height) << "\" " << style << ">" << title << "</rect>\n";
  } else {
    c.out << "<circle class=\"" << shape.name << "\" cx=\"" << SvgNumber(shape.x) << "\" cy=\"" << SvgNumber(-shape.y)
          << "\" r=\"" << SvgNumber(shape.radius) << "\" " << style << ">" << title << "</circle>\n";
  }
}

void Animation(Canvas& c, const EpisodeRecord& r, const RenderOptions& options, double size, double extent) {
  const double duration = std::max(1, r.length + 1) * options.seconds_per_step;
  const std::string timing = "dur=\"" + SvgNumber(duration) + "s\" repeatCount=\"indefinite\"";
  for (int a = 0; a < r.num_agents; ++a) {
    const bool learning = a < r.num_learning;
    const std::string colour = learning ? kPalette[a % kPaletteSize] : kOtherColour;
    std::string xs, ys, opacity;
    for (int t = 0; t <= r.length; ++t) {
      const std::size_t k = r.StateIndex(t, a);
      const std::string sep = t < r.length ? ";" : "";
      xs += SvgNumber(r.x[k]) + sep;
      ys += SvgNumber(-r.y[k]) + sep;
      opacity += std::string(r.alive[k] ? "1" : "0.25") + sep;
    }
    c.out << "<circle r=\"" << SvgNumber(size * (learning ? 1.1 : 0.9)) << "\" fill=\"" << colour
          << "\" stroke=\"#000000\" stroke-width=\"" << SvgNumber(size / 5) << "\"><title>" << options.style.AgentName(a, r.num_learning)
          << "</title><animate attributeName=\"cx\" values=\"" << xs << "\" " << timing
          << "/><animate attributeName=\"cy\" values=\"" << ys << "\" " << timing
          << "/><animate attributeName=\"opacity\" calcMode=\"discrete\" values=\"" << opacity << "\" " << timing
          << "/></circle>\n";
  }
  // A progress bar along the bottom edge shows the step being played.
  c.out << "<rect x=\"" << SvgNumber(-extent) << "\" y=\"" << SvgNumber(extent - size) << "\" height=\"" << SvgNumber(size * 0.6)
        << "\" width=\"0\" fill=\"#555555\"><animate attributeName=\"width\" values=\"0;" << SvgNumber(2 * extent)
        << "\" " << timing << "/></rect>\n";
}

}  // namespace

std::string RenderEpisodeSvg(const EpisodeRecord& r, const Scene& scene, std::span<const LabelRecord> labels,
                             const RenderOptions& options) {
  r.Validate("render");
  ValidateScene(scene, "render");
  const EpisodeStyle& style = options.style;
  ValidateStyle(style, "render");
  // The picture spans the boundary (or, with none, the tracks) and every other shape.
  double reach = 0.0;
  bool bounded = false;
  for (const SceneShape& shape : scene) {
    if (shape.role != SceneShape::Role::kBoundary) continue;
    reach = std::max(reach, shape.Reach());
    bounded = true;
  }
  if (!bounded) {
    for (std::size_t k = 0; k < r.x.size(); ++k) {
      reach = std::max({reach, std::abs(static_cast<double>(r.x[k])), std::abs(static_cast<double>(r.y[k]))});
    }
  }
  for (const SceneShape& shape : scene) reach = std::max(reach, shape.Reach());
  reach = std::max(reach, 1.0);
  // Other agents may start outside the boundary: leave room for them.
  for (int a = r.num_learning; a < r.num_agents; ++a) {
    const std::size_t k = r.StateIndex(0, a);
    reach = std::max({reach, std::abs(static_cast<double>(r.x[k])), std::abs(static_cast<double>(r.y[k]))});
  }
  const double extent = reach * 1.12;
  Canvas c;
  c.unit = 2 * extent / options.size_px;
  const double size = 6 * c.unit;  // marker size, m
  const double font = 14 * c.unit;

  // Verdicts: an agent is drawn as poor when any label calls it poor.
  std::map<int, std::vector<std::string>> poor;
  for (const auto& label : labels) {
    for (std::size_t i = 0; i < label.agents.size(); ++i) {
      if (label.agents[i].verdict == Verdict::kPoor) poor[static_cast<int>(i)].push_back(label.criterion);
    }
  }

  c.out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << options.size_px << "\" height=\""
        << options.size_px << "\" viewBox=\"" << SvgNumber(-extent) << " " << SvgNumber(-extent) << " " << SvgNumber(2 * extent) << " "
        << SvgNumber(2 * extent) << "\" font-family=\"sans-serif\" font-size=\"" << SvgNumber(font) << "\">\n";
  c.out << "<title>" << SvgEscape(r.environment + " episode " + std::to_string(r.id) + ": " + ToString(r.outcome) +
                               " after " + std::to_string(r.length) + " steps")
        << "</title>\n";
  c.out << "<rect x=\"" << SvgNumber(-extent) << "\" y=\"" << SvgNumber(-extent) << "\" width=\"" << SvgNumber(2 * extent)
        << "\" height=\"" << SvgNumber(2 * extent) << "\" fill=\"#f4f8fb\"/>\n";
  for (const SceneShape::Role role : {SceneShape::Role::kBoundary, SceneShape::Role::kRegion, SceneShape::Role::kObstacle}) {
    for (const SceneShape& shape : scene) {
      if (shape.role == role) Shape(c, shape);
    }
  }
  for (int a = r.num_learning; a < r.num_agents; ++a) {
    Track(c, r, a, kOtherColour, c.unit * 1.2, " stroke-dasharray=\"" + SvgNumber(4 * c.unit) + "," + SvgNumber(3 * c.unit) + "\"");
    const std::size_t k = r.StateIndex(0, a);
    c.out << "<circle cx=\"" << SvgNumber(r.x[k]) << "\" cy=\"" << SvgNumber(-r.y[k]) << "\" r=\"" << SvgNumber(size * 0.7)
          << "\" fill=\"" << kOtherColour << "\"><title>" << style.AgentName(a, r.num_learning) << " start</title></circle>\n";
  }
  for (int p = 0; p < r.num_learning; ++p) {
    const bool is_poor = poor.count(p) != 0;
    const std::string colour = kPalette[p % kPaletteSize];
    Track(c, r, p, colour, c.unit * (is_poor ? 3.5 : 2.5),
          is_poor ? " class=\"poor\" stroke-dasharray=\"" + SvgNumber(9 * c.unit) + "," + SvgNumber(5 * c.unit) + "\"" : " class=\"good\"");
    const std::size_t k = r.StateIndex(0, p);
    c.out << "<circle cx=\"" << SvgNumber(r.x[k]) << "\" cy=\"" << SvgNumber(-r.y[k]) << "\" r=\"" << SvgNumber(size * 0.7)
          << "\" fill=\"" << colour << "\"><title>" << style.AgentName(p, r.num_learning) << " start</title></circle>\n";
  }
  EventMarkers(c, r, style, size);
  for (const auto& label : labels) EvidenceOverlay(c, r, style, label, size);
  if (options.animate) Animation(c, r, options, size, extent);

  // Legend: one line per learning agent (colour, and its poor verdicts), then the outcome.
  const double lx = -extent + 12 * c.unit, line = font * 1.35;
  double ly = -extent + line;
  c.out << "<g class=\"legend\">\n<rect x=\"" << SvgNumber(-extent) << "\" y=\"" << SvgNumber(-extent) << "\" width=\""
        << SvgNumber(extent) << "\" height=\"" << SvgNumber(line * (r.num_learning + 1.6))
        << "\" fill=\"#ffffff\" fill-opacity=\"0.8\"/>\n";
  for (int p = 0; p < r.num_learning; ++p) {
    const bool is_poor = poor.count(p) != 0;
    std::string text = style.AgentName(p, r.num_learning);
    if (is_poor) {
      text += ": poor (";
      for (std::size_t i = 0; i < poor[p].size(); ++i) text += (i ? ", " : "") + poor[p][i];
      text += ")";
    } else if (!labels.empty()) {
      text += ": good";
    }
    c.out << "<line x1=\"" << SvgNumber(lx) << "\" y1=\"" << SvgNumber(ly - font / 3) << "\" x2=\"" << SvgNumber(lx + 30 * c.unit)
          << "\" y2=\"" << SvgNumber(ly - font / 3) << "\" stroke=\"" << kPalette[p % kPaletteSize] << "\" stroke-width=\""
          << SvgNumber(c.unit * (is_poor ? 3.5 : 2.5)) << "\""
          << (is_poor ? " stroke-dasharray=\"" + SvgNumber(9 * c.unit) + "," + SvgNumber(5 * c.unit) + "\"" : "") << "/>";
    c.out << "<text x=\"" << SvgNumber(lx + 36 * c.unit) << "\" y=\"" << SvgNumber(ly) << "\">" << SvgEscape(text) << "</text>\n";
    ly += line;
  }
  c.out << "<text x=\"" << SvgNumber(lx) << "\" y=\"" << SvgNumber(ly) << "\">"
        << SvgEscape("episode " + std::to_string(r.id) + ": " + ToString(r.outcome) + ", " + std::to_string(r.length) +
                  " steps; dashed grey: " + style.other_agents)
        << "</text>\n</g>\n</svg>\n";
  return c.out.str();
}

void WriteEpisodeSvg(const std::string& path, const EpisodeRecord& episode, const Scene& scene,
                     std::span<const LabelRecord> labels, const RenderOptions& options) {
  WriteFileAtomically(path, RenderEpisodeSvg(episode, scene, labels, options));
}

}  // namespace prefmarl
