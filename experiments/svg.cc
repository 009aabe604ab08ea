#include "experiments/svg.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace crowdrl::experiments {

std::string XmlEscape(absl::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Num(double v) {
  if (!std::isfinite(v)) return "0";
  std::string s = absl::StrFormat("%.2f", v);
  if (s == "-0.00") s = "0.00";
  return s;
}

Svg::Svg(double width, double height) : width_(width), height_(height) {}

void Svg::Rect(double x, double y, double w, double h, const std::string& fill,
               const std::string& extra) {
  absl::StrAppend(&body_, "<rect x=\"", Num(x), "\" y=\"", Num(y), "\" width=\"", Num(w),
                  "\" height=\"", Num(h), "\" fill=\"", fill, "\"", extra.empty() ? "" : " ",
                  extra, "/>\n");
}

void Svg::Line(double x1, double y1, double x2, double y2, const std::string& stroke,
               double width, const std::string& extra) {
  absl::StrAppend(&body_, "<line x1=\"", Num(x1), "\" y1=\"", Num(y1), "\" x2=\"", Num(x2),
                  "\" y2=\"", Num(y2), "\" stroke=\"", stroke, "\" stroke-width=\"", Num(width),
                  "\"", extra.empty() ? "" : " ", extra, "/>\n");
}

void Svg::Circle(double cx, double cy, double r, const std::string& fill,
                 const std::string& extra) {
  absl::StrAppend(&body_, "<circle cx=\"", Num(cx), "\" cy=\"", Num(cy), "\" r=\"", Num(r),
                  "\" fill=\"", fill, "\"", extra.empty() ? "" : " ", extra, "/>\n");
}

void Svg::Polyline(const std::vector<double>& xs, const std::vector<double>& ys,
                   const std::string& stroke, double width, const std::string& extra) {
  std::string points;
  for (size_t i = 0; i < xs.size() && i < ys.size(); ++i) {
    if (!points.empty()) points += ' ';
    absl::StrAppend(&points, Num(xs[i]), ",", Num(ys[i]));
  }
  absl::StrAppend(&body_, "<polyline points=\"", points, "\" fill=\"none\" stroke=\"", stroke,
                  "\" stroke-width=\"", Num(width), "\"", extra.empty() ? "" : " ", extra,
                  "/>\n");
}

void Svg::Text(double x, double y, absl::string_view text, double size,
               const std::string& anchor, const std::string& extra) {
  absl::StrAppend(&body_, "<text x=\"", Num(x), "\" y=\"", Num(y), "\" font-size=\"", Num(size),
                  "\" text-anchor=\"", anchor, "\"", extra.empty() ? "" : " ", extra, ">",
                  XmlEscape(text), "</text>\n");
}

void Svg::Raw(absl::string_view markup) { absl::StrAppend(&body_, markup); }

std::string Svg::str() const {
  return absl::StrCat(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"",
      Num(width_), "\" height=\"", Num(height_), "\" viewBox=\"0 0 ", Num(width_), " ",
      Num(height_), "\" font-family=\"sans-serif\">\n", body_, "</svg>\n");
}

std::string ColorMap(double t) {
  // Viridis at 5 stops, linearly interpolated.
  static constexpr std::array<std::array<double, 3>, 5> kStops = {{
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}}};
  if (!std::isfinite(t)) t = 0.0;
  t = std::clamp(t, 0.0, 1.0) * (kStops.size() - 1);
  const size_t i = std::min<size_t>(static_cast<size_t>(t), kStops.size() - 2);
  const double f = t - static_cast<double>(i);
  int rgb[3];
  for (int c = 0; c < 3; ++c) {
    rgb[c] = static_cast<int>(std::lround(kStops[i][c] + f * (kStops[i + 1][c] - kStops[i][c])));
  }
  return absl::StrFormat("#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
}

namespace {

constexpr std::array<const char*, 8> kPalette = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                                 "#9467bd", "#8c564b", "#e377c2", "#17becf"};

// "Nice" tick values covering [lo, hi].
std::vector<double> Ticks(double lo, double hi, int target = 5) {
  std::vector<double> out;
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
    out.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return out;
}

std::string TickLabel(double v) {
  const double a = std::abs(v);
  if (a >= 1e6) return absl::StrFormat("%.1fM", v / 1e6);
  if (a >= 1e4) return absl::StrFormat("%.0fk", v / 1e3);
  if (a == std::floor(a)) return absl::StrFormat("%.0f", v);
  if (a >= 1) return absl::StrFormat("%.1f", v);
  return absl::StrFormat("%.3g", v);
}

// Draws one plot into `svg` at offset (ox, oy).
void DrawPlot(Svg& svg, double ox, double oy, const std::vector<Series>& series,
              const PlotOptions& o) {
  const double left = 58, right = 24, top = 28, bottom = 42;
  const double pw = o.width - left - right, ph = o.height - top - bottom;
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (const Series& s : series) {
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xlo = std::min(xlo, s.x[i]);
      xhi = std::max(xhi, s.x[i]);
      ylo = std::min(ylo, s.y[i]);
      yhi = std::max(yhi, s.y[i]);
    }
  }
  if (!std::isfinite(xlo)) xlo = 0, xhi = 1, ylo = 0, yhi = 1;
  if (xhi <= xlo) xhi = xlo + 1;
  if (yhi <= ylo) {
    ylo -= 0.5;
    yhi += 0.5;
  }
  const double pad = 0.05 * (yhi - ylo);
  ylo -= pad;
  yhi += pad;
  auto X = [&](double x) { return ox + left + (x - xlo) / (xhi - xlo) * pw; };
  auto Y = [&](double y) { return oy + top + (1.0 - (y - ylo) / (yhi - ylo)) * ph; };
  svg.Rect(ox + left, oy + top, pw, ph, "#ffffff", "stroke=\"#888\"");
  for (double t : Ticks(ylo, yhi)) {
    svg.Line(ox + left, Y(t), ox + left + pw, Y(t), "#e5e5e5");
    svg.Text(ox + left - 5, Y(t) + 4, TickLabel(t), 10, "end");
  }
  for (double t : Ticks(xlo, xhi)) {
    svg.Line(X(t), oy + top + ph, X(t), oy + top + ph + 4, "#888");
    svg.Text(X(t), oy + top + ph + 16, TickLabel(t), 10, "middle");
  }
  svg.Text(ox + o.width / 2, oy + 18, o.title, 13, "middle", "font-weight=\"bold\"");
  svg.Text(ox + left + pw / 2, oy + o.height - 8, o.x_label, 11, "middle");
  svg.Text(ox + 14, oy + top + ph / 2, o.y_label, 11, "middle",
           absl::StrCat("transform=\"rotate(-90 ", Num(ox + 14), " ", Num(oy + top + ph / 2),
                        ")\""));
  for (size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    const std::string color = s.color.empty() ? kPalette[k % kPalette.size()] : s.color;
    std::vector<double> xs, ys;
    auto flush = [&]() {
      if (xs.size() >= 2) svg.Polyline(xs, ys, color, 1.5);
      if (xs.size() == 1) svg.Circle(xs[0], ys[0], 2, color);
      xs.clear();
      ys.clear();
    };
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        flush();
        continue;
      }
      xs.push_back(X(s.x[i]));
      ys.push_back(Y(s.y[i]));
    }
    flush();
  }
  // The legend on a translucent box over the lines.
  size_t longest = 0, named = 0;
  for (const Series& s : series) {
    if (!s.name.empty()) longest = std::max(longest, s.name.size()), ++named;
  }
  if (named > 0) {
    svg.Rect(ox + left + 4, oy + top + 3, 30 + 5.6 * static_cast<double>(longest),
             14 * static_cast<double>(named) + 4, "#ffffff", "opacity=\"0.85\"");
  }
  double ly = oy + top + 14;
  for (size_t k = 0; k < series.size(); ++k) {
    if (series[k].name.empty()) continue;
    const std::string color =
        series[k].color.empty() ? kPalette[k % kPalette.size()] : series[k].color;
    svg.Line(ox + left + 8, ly - 4, ox + left + 24, ly - 4, color, 2);
    svg.Text(ox + left + 28, ly, series[k].name, 10);
    ly += 14;
  }
}

}  // namespace

std::string LinePlot(const std::vector<Series>& series, const PlotOptions& options) {
  Svg svg(options.width, options.height);
  DrawPlot(svg, 0, 0, series, options);
  return svg.str();
}

std::string PlotGrid(const std::vector<std::pair<std::vector<Series>, PlotOptions>>& plots,
                     int columns) {
  columns = std::max(1, columns);
  double cw = 0, ch = 0;
  for (const auto& [series, o] : plots) {
    cw = std::max(cw, o.width);
    ch = std::max(ch, o.height);
  }
  const int rows = static_cast<int>((plots.size() + columns - 1) / columns);
  Svg svg(cw * std::min<double>(columns, plots.size()), ch * rows);
  for (size_t i = 0; i < plots.size(); ++i) {
    DrawPlot(svg, cw * static_cast<double>(i % columns), ch * static_cast<double>(i / columns),
             plots[i].first, plots[i].second);
  }
  return svg.str();
}

std::string Heatmap(const std::vector<std::vector<double>>& values,
                    const std::vector<std::string>& row_names,
                    const std::vector<std::string>& column_names, const HeatmapOptions& o) {
  const double left = 100, top = 74, c = o.cell;
  const size_t rows = row_names.size(), cols = column_names.size();
  const double grid_w = c * static_cast<double>(cols), grid_h = c * static_cast<double>(rows);
  // Wide enough for the title and the column label (about 7 px a character).
  const double text_w =
      7.0 * static_cast<double>(std::max(o.title.size(), o.column_label.size())) + 40;
  const double width = std::max(left + grid_w + 20, text_w);
  Svg svg(width, top + grid_h + 20);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& row : values) {
    for (double v : row) {
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
  }
  svg.Text(width / 2, 20, o.title, 13, "middle", "font-weight=\"bold\"");
  svg.Text(left + grid_w / 2, 42, o.column_label, 11, "middle");
  svg.Text(16, top + grid_h / 2, o.row_label, 11, "middle",
           absl::StrCat("transform=\"rotate(-90 16 ", Num(top + grid_h / 2), ")\""));
  for (size_t j = 0; j < cols; ++j) {
    svg.Text(left + c * (static_cast<double>(j) + 0.5), top - 10, column_names[j], 11, "middle");
  }
  for (size_t i = 0; i < rows; ++i) {
    const double y = top + c * static_cast<double>(i);
    svg.Text(left - 8, y + c / 2 + 4, row_names[i], 11, "end");
    for (size_t j = 0; j < cols; ++j) {
      const double v = i < values.size() && j < values[i].size() ? values[i][j] : std::nan("");
      const double x = left + c * static_cast<double>(j);
      if (!std::isfinite(v)) {
        svg.Rect(x, y, c, c, "#cccccc", "stroke=\"#fff\"");
        svg.Text(x + c / 2, y + c / 2 + 4, "-", 12, "middle");
        continue;
      }
      double t = hi > lo ? (v - lo) / (hi - lo) : 0.5;
      if (!o.higher_is_better) t = 1.0 - t;
      svg.Rect(x, y, c, c, ColorMap(t), "stroke=\"#fff\"");
      svg.Text(x + c / 2, y + c / 2 + 4, absl::StrFormat("%.*f", o.decimals, v), 12, "middle",
               t > 0.6 ? "fill=\"#000\"" : "fill=\"#fff\"");
    }
  }
  return svg.str();
}

}  // namespace crowdrl::experiments
