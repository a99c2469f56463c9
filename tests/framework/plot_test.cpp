// SVG charts: well-formed, one mark per point, histogram shares that add up.
#include <gtest/gtest.h>

#include <regex>

#include "prefmarl/core/plot.hpp"
#include "prefmarl/core/svg.hpp"

namespace prefmarl {
namespace {

int Count(const std::string& text, const std::string& part) {
  int n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

TEST(Svg, NumbersAndEscapes) {
  EXPECT_EQ(SvgNumber(12.5), "12.5");
  EXPECT_EQ(SvgNumber(-3.0), "-3");
  EXPECT_EQ(SvgNumber(-0.001), "0");
  EXPECT_EQ(SvgEscape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
  EXPECT_STRNE(SvgColour(0), SvgColour(1));
  EXPECT_STREQ(SvgColour(0), SvgColour(10));
}

TEST(Plot, LinePlotHasOnePolylinePerSeriesAndEveryPoint) {
  std::vector<Series> series = {{"a", {0, 1, 2}, {0.1, 0.5, 0.9}, {}}, {"b <x>", {0, 2}, {1, 0}, {}}};
  ChartOptions o;
  o.title = "T";
  const std::string svg = LinePlotSvg(series, o);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(Count(svg, "<polyline"), 2);
  EXPECT_NE(svg.find("b &lt;x&gt;"), std::string::npos);
  const std::regex points("points=\"([^\"]*)\"");
  std::vector<int> counts;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), points); it != std::sregex_iterator(); ++it) {
    counts.push_back(Count((*it)[1].str(), ","));
  }
  EXPECT_EQ(counts, (std::vector<int>{3, 2}));
}

TEST(Plot, ABandSpansTheChartAndWidensTheRangeToItself) {
  std::vector<Series> series = {{"a", {100, 200}, {0.5, 0.6}, {}}};
  ChartOptions o;
  o.bands = {{"base <95 %>", 0.2, 0.3, 0}};
  const std::string svg = LinePlotSvg(series, o);
  EXPECT_EQ(Count(svg, "class=\"band\""), 1);
  EXPECT_NE(svg.find("base &lt;95 %&gt;"), std::string::npos);
  // The y axis now reaches down to the band: a tick at 0.2 exists, which the data alone lacks.
  EXPECT_NE(svg.find(">0.2</text>"), std::string::npos);
  EXPECT_EQ(LinePlotSvg(series, ChartOptions{}).find(">0.2</text>"), std::string::npos);
}

TEST(Plot, ScatterLabelsEveryPoint) {
  std::vector<Series> series = {{"lambda", {0.4, 0.5}, {0.8, 0.9}, {"0.1", "1.0"}}};
  const std::string svg = ScatterPlotSvg(series, ChartOptions{});
  EXPECT_EQ(Count(svg, "<circle"), 2);
  EXPECT_NE(svg.find(">0.1</text>"), std::string::npos);
  EXPECT_NE(svg.find(">1.0</text>"), std::string::npos);
}

TEST(Plot, HistogramDrawsEachSampleWithItsSize) {
  std::vector<Sample> samples = {{"good", {1, 1, 2, 3}}, {"poor", {-1, -2}}};
  const std::string svg = HistogramSvg(samples, ChartOptions{}, 5);
  EXPECT_NE(svg.find("good (n=4)"), std::string::npos);
  EXPECT_NE(svg.find("poor (n=2)"), std::string::npos);
  EXPECT_EQ(Count(svg, "fill-opacity"), 2);
}

}  // namespace
}  // namespace prefmarl
