#include "prefmarl/core/plot.hpp"

#include <algorithm>
#include <fstream>
#include <cmath>
#include <limits>
#include <sstream>

#include "prefmarl/core/error.hpp"
#include "prefmarl/core/svg.hpp"

namespace prefmarl {
namespace {

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void Finish() {
    if (!std::isfinite(lo)) lo = 0.0, hi = 1.0;
    if (hi - lo < 1e-12) {
      const double pad = std::max(1e-6, std::abs(lo) * 0.05);
      lo -= pad;
      hi += pad;
    }
  }
};

// A "nice" tick step covering `span` in about `count` ticks.
double TickStep(double span, int count) {
  const double raw = span / count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * magnitude >= raw) return m * magnitude;
  }
  return 10.0 * magnitude;
}

std::string TickText(double v, double step) {
  std::ostringstream s;
  const double a = std::abs(v);
  // Millions and thousands as 20M and 5k (environment steps), tiny values in scientific notation.
  if (a >= 1e6 && step >= 1e5) {
    s << TickText(v / 1e6, step / 1e6) << "M";
  } else if (a >= 1e4 && step >= 1e3) {
    s << TickText(v / 1e3, step / 1e3) << "k";
  } else if (a != 0.0 && a < 1e-3) {
    s.precision(2);
    s << std::scientific << v;
  } else {
    const int decimals = step >= 1.0 ? 0 : static_cast<int>(std::ceil(-std::log10(step)));
    s.precision(std::max(0, decimals));
    s << std::fixed << v;
  }
  return s.str();
}

// Axes, ticks, labels and title; maps data to pixels.
class Frame {
 public:
  Frame(const ChartOptions& o, Range x, Range y) : o_(o), x_(x), y_(y) {
    left_ = 70;
    right_ = o.width - 30;
    top_ = o.title.empty() ? 20 : 40;
    bottom_ = o.height - 50;
  }
  double X(double v) const { return left_ + (v - x_.lo) / (x_.hi - x_.lo) * (right_ - left_); }
  double Y(double v) const { return bottom_ - (v - y_.lo) / (y_.hi - y_.lo) * (bottom_ - top_); }

  void Begin(std::ostringstream& s) const {
    s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << o_.width << "\" height=\"" << o_.height
      << "\" viewBox=\"0 0 " << o_.width << " " << o_.height << "\" font-family=\"sans-serif\" font-size=\"12\">\n";
    s << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
    if (!o_.title.empty()) {
      s << "<text x=\"" << o_.width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"15\">"
        << SvgEscape(o_.title) << "</text>\n";
    }
    s << "<g stroke=\"#ccc\" stroke-width=\"1\">\n";
    const double xs = TickStep(x_.hi - x_.lo, 6), ys = TickStep(y_.hi - y_.lo, 6);
    for (double v = std::ceil(x_.lo / xs) * xs; v <= x_.hi + 1e-9 * xs; v += xs) {
      s << "<line x1=\"" << SvgNumber(X(v)) << "\" y1=\"" << top_ << "\" x2=\"" << SvgNumber(X(v)) << "\" y2=\""
        << bottom_ << "\"/>\n";
    }
    for (double v = std::ceil(y_.lo / ys) * ys; v <= y_.hi + 1e-9 * ys; v += ys) {
      s << "<line x1=\"" << left_ << "\" y1=\"" << SvgNumber(Y(v)) << "\" x2=\"" << right_ << "\" y2=\""
        << SvgNumber(Y(v)) << "\"/>\n";
    }
    s << "</g>\n<g fill=\"#333\">\n";
    for (double v = std::ceil(x_.lo / xs) * xs; v <= x_.hi + 1e-9 * xs; v += xs) {
      s << "<text x=\"" << SvgNumber(X(v)) << "\" y=\"" << bottom_ + 16 << "\" text-anchor=\"middle\">"
        << TickText(v, xs) << "</text>\n";
    }
    for (double v = std::ceil(y_.lo / ys) * ys; v <= y_.hi + 1e-9 * ys; v += ys) {
      s << "<text x=\"" << left_ - 6 << "\" y=\"" << SvgNumber(Y(v) + 4) << "\" text-anchor=\"end\">"
        << TickText(v, ys) << "</text>\n";
    }
    s << "<text x=\"" << (left_ + right_) / 2 << "\" y=\"" << o_.height - 12 << "\" text-anchor=\"middle\">"
      << SvgEscape(o_.x_label) << "</text>\n";
    s << "<text transform=\"translate(16," << (top_ + bottom_) / 2 << ") rotate(-90)\" text-anchor=\"middle\">"
      << SvgEscape(o_.y_label) << "</text>\n</g>\n";
    s << "<rect x=\"" << left_ << "\" y=\"" << top_ << "\" width=\"" << right_ - left_ << "\" height=\""
      << bottom_ - top_ << "\" fill=\"none\" stroke=\"#333\"/>\n";
    for (const Band& band : o_.bands) {
      const double y0 = Y(std::max(band.low, band.high)), y1 = Y(std::min(band.low, band.high));
      s << "<rect class=\"band\" x=\"" << left_ << "\" y=\"" << SvgNumber(y0) << "\" width=\"" << right_ - left_
        << "\" height=\"" << SvgNumber(std::max(1.0, y1 - y0)) << "\" fill=\"" << SvgColour(band.colour)
        << "\" fill-opacity=\"0.18\"><title>" << SvgEscape(band.label) << "</title></rect>\n";
    }
  }

  void Legend(std::ostringstream& s, const std::vector<std::string>& labels) const {
    s << "<g class=\"legend\">\n";
    for (std::size_t i = 0; i < labels.size(); ++i) {
      const double y = top_ + 14 + 16.0 * static_cast<double>(i);
      s << "<rect x=\"" << left_ + 10 << "\" y=\"" << SvgNumber(y - 9) << "\" width=\"12\" height=\"10\" fill=\""
        << SvgColour(static_cast<int>(i)) << "\"/><text x=\"" << left_ + 28 << "\" y=\"" << SvgNumber(y) << "\">"
        << SvgEscape(labels[i]) << "</text>\n";
    }
    s << "</g>\n";
  }

 private:
  ChartOptions o_;
  Range x_, y_;
  int left_, right_, top_, bottom_;
};

void Ranges(std::span<const Series> series, const ChartOptions& o, Range* x, Range* y) {
  for (const auto& s : series) {
    for (double v : s.x) x->Add(v);
    for (double v : s.y) y->Add(v);
  }
  for (const Band& band : o.bands) {
    y->Add(band.low);
    y->Add(band.high);
  }
  if (o.y_min < o.y_max) {
    y->lo = o.y_min;
    y->hi = o.y_max;
  }
  x->Finish();
  y->Finish();
}

// The frame fitted to `series`, with the axes already written to `s`.
Frame BeginChart(std::span<const Series> series, const ChartOptions& options, std::ostringstream& s) {
  Range x, y;
  Ranges(series, options, &x, &y);
  Frame frame(options, x, y);
  frame.Begin(s);
  return frame;
}

std::vector<std::string> Labels(std::span<const Series> series) {
  std::vector<std::string> labels;
  for (const auto& s : series) labels.push_back(s.label);
  return labels;
}

}  // namespace

std::string LinePlotSvg(std::span<const Series> series, const ChartOptions& options) {
  std::ostringstream s;
  const Frame frame = BeginChart(series, options, s);
  for (std::size_t i = 0; i < series.size(); ++i) {
    s << "<polyline fill=\"none\" stroke-width=\"2\" stroke=\"" << SvgColour(static_cast<int>(i)) << "\" points=\"";
    const auto& ser = series[i];
    for (std::size_t k = 0; k < std::min(ser.x.size(), ser.y.size()); ++k) {
      if (std::isfinite(ser.y[k])) s << SvgNumber(frame.X(ser.x[k])) << "," << SvgNumber(frame.Y(ser.y[k])) << " ";
    }
    s << "\"><title>" << SvgEscape(ser.label) << "</title></polyline>\n";
  }
  frame.Legend(s, Labels(series));
  s << "</svg>\n";
  return s.str();
}

std::string ScatterPlotSvg(std::span<const Series> series, const ChartOptions& options) {
  std::ostringstream s;
  const Frame frame = BeginChart(series, options, s);
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto& ser = series[i];
    for (std::size_t k = 0; k < std::min(ser.x.size(), ser.y.size()); ++k) {
      const double px = frame.X(ser.x[k]), py = frame.Y(ser.y[k]);
      const std::string label = k < ser.point_labels.size() ? ser.point_labels[k] : "";
      s << "<circle cx=\"" << SvgNumber(px) << "\" cy=\"" << SvgNumber(py) << "\" r=\"5\" fill=\""
        << SvgColour(static_cast<int>(i)) << "\"><title>" << SvgEscape(ser.label + (label.empty() ? "" : " " + label))
        << "</title></circle>\n";
      if (!label.empty()) {
        s << "<text x=\"" << SvgNumber(px + 7) << "\" y=\"" << SvgNumber(py - 6) << "\">" << SvgEscape(label)
          << "</text>\n";
      }
    }
  }
  frame.Legend(s, Labels(series));
  s << "</svg>\n";
  return s.str();
}

std::string HistogramSvg(std::span<const Sample> samples, const ChartOptions& options, int bins) {
  bins = std::max(1, bins);
  Range x;
  for (const auto& sample : samples) {
    for (double v : sample.values) x.Add(v);
  }
  x.Finish();
  const double width = (x.hi - x.lo) / bins;
  std::vector<std::vector<double>> shares(samples.size(), std::vector<double>(static_cast<std::size_t>(bins), 0.0));
  Range y;
  y.Add(0.0);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& values = samples[i].values;
    for (double v : values) {
      if (!std::isfinite(v)) continue;
      const int b = std::clamp(static_cast<int>((v - x.lo) / width), 0, bins - 1);
      shares[i][static_cast<std::size_t>(b)] += 1.0 / static_cast<double>(values.size());
    }
    for (double share : shares[i]) y.Add(share);
  }
  ChartOptions o = options;
  if (o.y_label.empty()) o.y_label = "share of the sample";
  if (o.y_min < o.y_max) y.lo = o.y_min, y.hi = o.y_max;
  y.Finish();
  const Frame frame(o, x, y);
  std::ostringstream s;
  frame.Begin(s);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    s << "<g fill=\"" << SvgColour(static_cast<int>(i)) << "\" fill-opacity=\"0.45\">\n";
    for (int b = 0; b < bins; ++b) {
      const double share = shares[i][static_cast<std::size_t>(b)];
      if (share <= 0.0) continue;
      const double x0 = frame.X(x.lo + b * width), x1 = frame.X(x.lo + (b + 1) * width);
      s << "<rect x=\"" << SvgNumber(x0) << "\" y=\"" << SvgNumber(frame.Y(share)) << "\" width=\""
        << SvgNumber(x1 - x0) << "\" height=\"" << SvgNumber(frame.Y(0.0) - frame.Y(share)) << "\"/>\n";
    }
    s << "</g>\n";
  }
  std::vector<std::string> labels;
  for (const auto& sample : samples) labels.push_back(sample.label + " (n=" + std::to_string(sample.values.size()) + ")");
  frame.Legend(s, labels);
  s << "</svg>\n";
  return s.str();
}

namespace {
std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream stream(line);
  for (std::string cell; std::getline(stream, cell, ',');) cells.push_back(cell);
  return cells;
}
}  // namespace

std::string CsvLinePlotSvg(const std::string& csv_path, const std::string& x, const std::vector<std::string>& ys,
                           const ChartOptions& options) {
  std::ifstream in(csv_path, std::ios::binary);
  if (!in) throw FileError(csv_path + ": cannot open");
  // A binary file's bytes would otherwise end up in the "columns:" list below. Text has no
  // control characters but tab and line ends.
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const bool binary = std::any_of(head.begin(), head.end(), [](char c) {
    return static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\r' && c != '\n';
  });
  if (binary) throw FileError(csv_path + ": not a CSV text file (it holds binary data); expected a header row of column names");
  in.clear();
  in.seekg(0);
  std::string line;
  if (!std::getline(in, line)) throw FileError(csv_path + ": empty, expected a header row");
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const auto header = SplitCsvLine(line);
  const auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw FileError(csv_path + ": no column '" + name + "'; columns: " + line);
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t x_column = column(x);
  std::vector<std::size_t> y_columns;
  std::vector<Series> series;
  for (const auto& y : ys) {
    y_columns.push_back(column(y));
    series.push_back({y, {}, {}, {}});
  }
  for (int number = 2; std::getline(in, line); ++number) {
    const auto cells = SplitCsvLine(line);
    if (cells.size() != header.size()) {
      throw FileError(csv_path + ":" + std::to_string(number) + ": " + std::to_string(cells.size()) +
                      " values for " + std::to_string(header.size()) + " columns");
    }
    for (std::size_t i = 0; i < ys.size(); ++i) {
      series[i].x.push_back(std::strtod(cells[x_column].c_str(), nullptr));
      series[i].y.push_back(std::strtod(cells[y_columns[i]].c_str(), nullptr));
    }
  }
  return LinePlotSvg(series, options);
}

}  // namespace prefmarl
