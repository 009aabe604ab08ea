// Self-contained SVG pictures (no scripts, no external files): an element
// builder, line plots of training curves and heatmaps. Every picture opens
// in a web browser.
#ifndef CROWDRL_EXPERIMENTS_SVG_H_
#define CROWDRL_EXPERIMENTS_SVG_H_

#include <string>
#include <vector>

#include "absl/strings/string_view.h"

namespace crowdrl::experiments {

// Escapes &, <, >, " for text and attribute values.
std::string XmlEscape(absl::string_view text);

// An SVG document being built: elements are appended as text.
class Svg {
 public:
  Svg(double width, double height);
  void Rect(double x, double y, double w, double h, const std::string& fill,
            const std::string& extra = "");
  void Line(double x1, double y1, double x2, double y2, const std::string& stroke,
            double width = 1.0, const std::string& extra = "");
  void Circle(double cx, double cy, double r, const std::string& fill,
              const std::string& extra = "");
  void Polyline(const std::vector<double>& xs, const std::vector<double>& ys,
                const std::string& stroke, double width = 1.5, const std::string& extra = "");
  // anchor: "start" | "middle" | "end".
  void Text(double x, double y, absl::string_view text, double size = 12,
            const std::string& anchor = "start", const std::string& extra = "");
  // Raw markup (callers escape their text).
  void Raw(absl::string_view markup);
  std::string str() const;  // the finished document, with the XML prolog

 private:
  double width_, height_;
  std::string body_;
};

// "#rrggbb" of a perceptually ordered colour map (viridis-like) at t in [0, 1].
std::string ColorMap(double t);

// A number for an SVG attribute: fixed, 2 decimals, no "-0.00".
std::string Num(double v);

struct Series {
  std::string name;
  std::vector<double> x, y;  // NaN y values break the line
  std::string color;         // empty: picked from a palette
};

struct PlotOptions {
  std::string title, x_label, y_label;
  double width = 480, height = 300;
};

// One line plot with axes, ticks, grid and a legend.
std::string LinePlot(const std::vector<Series>& series, const PlotOptions& options);

// A grid of small line plots (one per entry), `columns` per row, as one SVG.
std::string PlotGrid(const std::vector<std::pair<std::vector<Series>, PlotOptions>>& plots,
                     int columns);

struct HeatmapOptions {
  std::string title, row_label, column_label;
  bool higher_is_better = true;  // picks the colour direction
  int decimals = 1;  // of the printed cell values
  double cell = 64;  // px per cell
};

// values[row][column]; NaN cells are grey with "-".
std::string Heatmap(const std::vector<std::vector<double>>& values,
                    const std::vector<std::string>& row_names,
                    const std::vector<std::string>& column_names, const HeatmapOptions& options);

}  // namespace crowdrl::experiments

#endif  // CROWDRL_EXPERIMENTS_SVG_H_
