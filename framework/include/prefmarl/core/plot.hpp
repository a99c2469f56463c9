// SVG charts for run reports and the paper's figures: line plots (learning curves), overlaid
// histograms (learned-reward distributions of good and poor agents, Fig. 3) and labelled scatter
// plots (the lambda trade-off, Fig. 5). Plain SVG that any browser or vector editor opens.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace prefmarl {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::vector<std::string> point_labels;  // scatter only: text beside each point (may be empty)
};

// A horizontal band across the chart (a reference's interval, e.g. the base policy's in Fig. 5),
// drawn under the data in the colour of series `colour` (its index), half transparent.
struct Band {
  std::string label;
  double low = 0.0, high = 0.0;
  int colour = 0;
};

struct ChartOptions {
  std::string title, x_label, y_label;
  int width = 720, height = 420;
  // Fixed y range when y_min < y_max; otherwise fitted to the data (and the bands).
  double y_min = 0.0, y_max = 0.0;
  std::vector<Band> bands;
};

// One polyline per series, with axes, ticks and a legend.
std::string LinePlotSvg(std::span<const Series> series, const ChartOptions& options);
// One marker per point (x, y) per series, each with its point label.
std::string ScatterPlotSvg(std::span<const Series> series, const ChartOptions& options);

struct Sample {
  std::string label;
  std::vector<double> values;
};
// Overlaid, semi-transparent histograms of the samples over common bins (y = share of the sample).
std::string HistogramSvg(std::span<const Sample> samples, const ChartOptions& options, int bins = 40);

// A line plot of columns `ys` against column `x` of a CSV file with a header row (a run's
// metrics.csv). FileError names the file and a column that is not there.
std::string CsvLinePlotSvg(const std::string& csv_path, const std::string& x, const std::vector<std::string>& ys,
                           const ChartOptions& options);

}  // namespace prefmarl
