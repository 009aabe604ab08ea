#include "experiments/render.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "env/reward.h"
#include "experiments/svg.h"

namespace crowdrl::experiments {

namespace {

constexpr const char* kRobotColor = "#f2c200";    // yellow, as the paper's Fig. 4
constexpr const char* kVisibleColor = "#2b6cd4";  // blue: inside the sensor range
constexpr const char* kHiddenColor = "#d43b2b";   // red: outside
constexpr const char* kPredColor = "#ff9a1f";     // orange: predicted positions

EpisodeFrame Capture(const env::CrowdEnv& env) {
  EpisodeFrame f;
  f.time = env.time();
  f.robot = env.robot().position;
  for (const env::AgentState& h : env.humans()) f.humans.push_back(h.position);
  f.visible = env.visible();
  f.predictions = env.predictions();
  return f;
}

// World (m) to picture (px): square view around everything in the trace.
struct View {
  double cx = 0, cy = 0, half = 10, scale = 28, margin = 40, top = 44;
  double X(double x) const { return margin + (x - (cx - half)) * scale; }
  double Y(double y) const { return top + ((cy + half) - y) * scale; }
  double size() const { return 2 * half * scale; }
};

std::string Values(const std::vector<double>& v) {
  std::vector<std::string> parts;
  parts.reserve(v.size());
  // One decimal of a pixel keeps long animations small.
  for (double x : v) parts.push_back(absl::StrFormat("%.1f", std::isfinite(x) ? x : 0.0));
  return absl::StrJoin(parts, ";");
}

std::string Animate(const std::string& attribute, const std::string& values, double dur,
                    bool discrete) {
  return absl::StrCat("<animate attributeName=\"", attribute, "\" values=\"", values,
                      "\" dur=\"", Num(dur), "s\" repeatCount=\"indefinite\"",
                      discrete ? " calcMode=\"discrete\"" : "", "/>");
}

uint32_t Crc32(const std::string& data, size_t begin) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t n = 0; n < 256; ++n) {
      uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[n] = c;
    }
    return t;
  }();
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = begin; i < data.size(); ++i) {
    c = table[(c ^ static_cast<uint8_t>(data[i])) & 0xFF] ^ (c >> 8);
  }
  return c ^ 0xFFFFFFFFu;
}

void PutU32(std::string* out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out->push_back(static_cast<char>((v >> s) & 0xFF));
}

void Chunk(std::string* png, const char* type, const std::string& data) {
  PutU32(png, static_cast<uint32_t>(data.size()));
  const size_t start = png->size();
  png->append(type, 4);
  png->append(data);
  PutU32(png, Crc32(*png, start));
}

}  // namespace

EpisodeTrace RecordEpisode(env::CrowdEnv& env, env::RobotPolicy& policy, uint32_t seed) {
  EpisodeTrace trace;
  env.Reset(seed);
  policy.Reset(env);
  trace.seed = seed;
  trace.time_step = env.params().time_step;
  trace.robot_radius = env.robot().radius;
  trace.sensor_range = env.params().robot.sensor_range;
  trace.goal = env.robot().goal;
  for (const env::AgentState& h : env.humans()) trace.human_radius.push_back(h.radius);
  trace.predict_steps = env.predictions().empty() ? 0 : env.params().predict_steps;
  trace.frames.push_back(Capture(env));
  const int limit = static_cast<int>(std::ceil(env.params().time_limit / trace.time_step)) + 1;
  for (int step = 0; step < limit && !env.done(); ++step) {
    env.Step(policy.Act(env));
    trace.frames.push_back(Capture(env));
  }
  trace.outcome = env.episode().outcome;
  trace.episode_return = env.episode().episode_return;
  return trace;
}

std::string RenderEpisodeSvg(const EpisodeTrace& trace, const EpisodeSvgOptions& options) {
  const std::string title =
      !options.title.empty()
          ? options.title
          : absl::StrFormat("seed %u: %s after %.2f s, return %.2f", trace.seed,
                            env::OutcomeName(trace.outcome), trace.frames.back().time,
                            trace.episode_return);
  // Long titles wrap at " | ".
  const std::vector<std::string> title_lines = absl::StrSplit(title, " | ");
  View view;
  view.scale = options.pixels_per_m;
  view.top = 24 + 18.0 * static_cast<double>(title_lines.size());
  double lo_x = trace.goal.x(), hi_x = lo_x, lo_y = trace.goal.y(), hi_y = lo_y;
  for (const EpisodeFrame& f : trace.frames) {
    auto grow = [&](const Eigen::Vector2d& p) {
      lo_x = std::min(lo_x, p.x()), hi_x = std::max(hi_x, p.x());
      lo_y = std::min(lo_y, p.y()), hi_y = std::max(hi_y, p.y());
    };
    grow(f.robot);
    for (const Eigen::Vector2d& h : f.humans) grow(h);
  }
  view.cx = (lo_x + hi_x) / 2;
  view.cy = (lo_y + hi_y) / 2;
  view.half = std::max(hi_x - lo_x, hi_y - lo_y) / 2 + 1.0;
  const double w = view.size() + 2 * view.margin, h = view.size() + view.top + 56;
  Svg svg(w, h);
  svg.Rect(0, 0, w, h, "#ffffff");
  for (size_t i = 0; i < title_lines.size(); ++i) {
    svg.Text(w / 2, 24 + 18.0 * static_cast<double>(i), title_lines[i], 14, "middle",
             "font-weight=\"bold\"");
  }
  svg.Rect(view.margin, view.top, view.size(), view.size(), "#fafafa", "stroke=\"#999\"");
  // Everything inside the arena is clipped to it (the sensor ring may reach out).
  svg.Raw(absl::StrCat("<defs><clipPath id=\"arena\"><rect x=\"", Num(view.margin), "\" y=\"",
                       Num(view.top), "\" width=\"", Num(view.size()), "\" height=\"",
                       Num(view.size()), "\"/></clipPath></defs>\n<g clip-path=\"url(#arena)\">\n"));
  // Metre grid.
  for (double g = std::ceil(view.cx - view.half); g <= view.cx + view.half; g += 2) {
    svg.Line(view.X(g), view.top, view.X(g), view.top + view.size(), "#eeeeee");
  }
  for (double g = std::ceil(view.cy - view.half); g <= view.cy + view.half; g += 2) {
    svg.Line(view.margin, view.Y(g), view.margin + view.size(), view.Y(g), "#eeeeee");
  }
  const size_t n = trace.human_radius.size();
  const size_t frames = trace.frames.size();
  const double dur = std::max(1.0, static_cast<double>(frames) * trace.time_step);
  // Paths: humans grey, robot yellow; start and goal marked.
  // A human that reached its goal is replaced elsewhere: its path breaks
  // where it moved further in one step than any human can walk.
  const double max_step = 2.0 * trace.time_step * 1.5 + 0.5;  // m
  for (size_t i = 0; i < n; ++i) {
    std::vector<double> xs, ys;
    for (size_t t = 0; t < frames; ++t) {
      const Eigen::Vector2d& p = trace.frames[t].humans[i];
      if (t > 0 && (p - trace.frames[t - 1].humans[i]).norm() > max_step) {
        if (xs.size() >= 2) svg.Polyline(xs, ys, "#c8c8c8", 1.0);
        xs.clear();
        ys.clear();
      }
      xs.push_back(view.X(p.x()));
      ys.push_back(view.Y(p.y()));
    }
    if (xs.size() >= 2) svg.Polyline(xs, ys, "#c8c8c8", 1.0);
  }
  {
    std::vector<double> xs, ys;
    for (const EpisodeFrame& f : trace.frames) {
      xs.push_back(view.X(f.robot.x()));
      ys.push_back(view.Y(f.robot.y()));
    }
    svg.Polyline(xs, ys, "#c89b00", 2.0);
  }
  const EpisodeFrame& first = trace.frames.front();
  svg.Circle(view.X(first.robot.x()), view.Y(first.robot.y()), 3, "#000");
  const double gx = view.X(trace.goal.x()), gy = view.Y(trace.goal.y());
  svg.Line(gx - 6, gy - 6, gx + 6, gy + 6, "#000", 2);
  svg.Line(gx - 6, gy + 6, gx + 6, gy - 6, "#000", 2);
  svg.Text(gx + 8, gy - 8, "goal", 11);

  // Agents: at the last frame (static) or moving (animated).
  const EpisodeFrame& last = trace.frames.back();
  auto series = [&](auto get) {
    std::vector<double> v;
    v.reserve(frames);
    for (const EpisodeFrame& f : trace.frames) v.push_back(get(f));
    return Values(v);
  };
  const int K = trace.predict_steps;
  for (size_t i = 0; i < n; ++i) {
    const double r = trace.human_radius[i] * view.scale;
    // Predictions first, under the humans.
    for (int k = 1; k <= K; ++k) {
      const size_t idx = i * static_cast<size_t>(K) + static_cast<size_t>(k - 1);
      const double opacity = 0.55 - 0.08 * k;
      if (!options.animate) {
        if (!last.visible[i] || idx >= last.predictions.size()) continue;
        svg.Circle(view.X(last.predictions[idx].x()), view.Y(last.predictions[idx].y()), r * 0.5,
                   kPredColor, absl::StrCat("opacity=\"", Num(opacity), "\""));
        continue;
      }
      const auto px = series([&](const EpisodeFrame& f) {
        return view.X(idx < f.predictions.size() && f.visible[i] ? f.predictions[idx].x()
                                                                 : f.humans[i].x());
      });
      const auto py = series([&](const EpisodeFrame& f) {
        return view.Y(idx < f.predictions.size() && f.visible[i] ? f.predictions[idx].y()
                                                                 : f.humans[i].y());
      });
      const auto op = series([&](const EpisodeFrame& f) { return f.visible[i] ? opacity : 0.0; });
      svg.Raw(absl::StrCat("<circle r=\"", Num(r * 0.5), "\" fill=\"", kPredColor, "\">",
                           Animate("cx", px, dur, false), Animate("cy", py, dur, false),
                           Animate("opacity", op, dur, true), "</circle>\n"));
    }
    if (!options.animate) {
      svg.Circle(view.X(last.humans[i].x()), view.Y(last.humans[i].y()), r,
                 last.visible[i] ? kVisibleColor : kHiddenColor, "opacity=\"0.85\"");
      continue;
    }
    std::vector<std::string> fills;
    for (const EpisodeFrame& f : trace.frames) {
      fills.push_back(f.visible[i] ? kVisibleColor : kHiddenColor);
    }
    svg.Raw(absl::StrCat(
        "<circle r=\"", Num(r), "\" opacity=\"0.85\">",
        Animate("cx", series([&](const EpisodeFrame& f) { return view.X(f.humans[i].x()); }), dur,
                false),
        Animate("cy", series([&](const EpisodeFrame& f) { return view.Y(f.humans[i].y()); }), dur,
                false),
        Animate("fill", absl::StrJoin(fills, ";"), dur, true), "</circle>\n"));
  }
  const double rr = trace.robot_radius * view.scale;
  const double sensor = (trace.sensor_range + trace.robot_radius) * view.scale;
  if (!options.animate) {
    svg.Circle(view.X(last.robot.x()), view.Y(last.robot.y()), sensor, "none",
               "stroke=\"#c89b00\" stroke-dasharray=\"4 4\"");
    svg.Circle(view.X(last.robot.x()), view.Y(last.robot.y()), rr, kRobotColor,
               "stroke=\"#000\"");
  } else {
    const auto rx = series([&](const EpisodeFrame& f) { return view.X(f.robot.x()); });
    const auto ry = series([&](const EpisodeFrame& f) { return view.Y(f.robot.y()); });
    svg.Raw(absl::StrCat("<circle r=\"", Num(sensor),
                         "\" fill=\"none\" stroke=\"#c89b00\" stroke-dasharray=\"4 4\">",
                         Animate("cx", rx, dur, false), Animate("cy", ry, dur, false),
                         "</circle>\n"));
    svg.Raw(absl::StrCat("<circle r=\"", Num(rr), "\" fill=\"", kRobotColor,
                         "\" stroke=\"#000\">", Animate("cx", rx, dur, false),
                         Animate("cy", ry, dur, false), "</circle>\n"));
  }
  svg.Raw("</g>\n");
  // The time bar and the legend, outside the arena.
  if (options.animate) {
    svg.Rect(view.margin, view.top + view.size() + 8, view.size(), 6, "#eeeeee");
    svg.Raw(absl::StrCat("<rect x=\"", Num(view.margin), "\" y=\"",
                         Num(view.top + view.size() + 8), "\" height=\"6\" fill=\"#c89b00\">",
                         Animate("width", absl::StrCat("0;", Num(view.size())), dur, false),
                         "</rect>\n"));
  }
  const double ly = h - 18;
  double lx = view.margin;
  auto legend = [&](const char* color, const std::string& label) {
    svg.Circle(lx + 6, ly - 4, 6, color);
    svg.Text(lx + 16, ly, label, 11);
    lx += 22 + 6.5 * static_cast<double>(label.size());
  };
  legend(kRobotColor, "robot");
  legend(kVisibleColor, "human in sensor range");
  legend(kHiddenColor, "human out of range");
  if (K > 0) legend(kPredColor, absl::StrCat("predicted t+1..t+", K));
  svg.Text(w - view.margin, ly, absl::StrFormat("%.2f s", last.time), 11, "end");
  return svg.str();
}

double RiskAt(const RiskScene& scene, const Eigen::Vector2d& point, double sigma) {
  std::vector<double> speeds, distances;
  for (size_t i = 0; i < scene.positions.size(); ++i) {
    const double centre = (scene.positions[i] - point).norm();
    if (centre - scene.radii[i] - scene.robot_radius <= scene.sensor_range) {
      speeds.push_back(scene.velocities[i].norm());
      distances.push_back(centre);
    }
  }
  return env::RiskField(speeds.data(), distances.data(), static_cast<int>(speeds.size()), sigma);
}

std::string EncodePng(int width, int height, const std::vector<uint8_t>& rgb) {
  // Raw scanlines, each with filter byte 0.
  std::string raw;
  raw.reserve(static_cast<size_t>(height) * (1 + 3 * static_cast<size_t>(width)));
  for (int y = 0; y < height; ++y) {
    raw.push_back(0);
    raw.append(reinterpret_cast<const char*>(rgb.data()) + static_cast<size_t>(y) * width * 3,
               static_cast<size_t>(width) * 3);
  }
  // zlib stream of stored (uncompressed) deflate blocks.
  std::string z = {0x78, 0x01};
  for (size_t pos = 0; pos < raw.size() || pos == 0;) {
    const size_t len = std::min<size_t>(65535, raw.size() - pos);
    const bool final_block = pos + len >= raw.size();
    z.push_back(final_block ? 1 : 0);
    z.push_back(static_cast<char>(len & 0xFF));
    z.push_back(static_cast<char>(len >> 8));
    z.push_back(static_cast<char>(~len & 0xFF));
    z.push_back(static_cast<char>((~len >> 8) & 0xFF));
    z.append(raw, pos, len);
    pos += len;
    if (final_block) break;
  }
  uint32_t a = 1, b = 0;
  for (char c : raw) {
    a = (a + static_cast<uint8_t>(c)) % 65521;
    b = (b + a) % 65521;
  }
  PutU32(&z, (b << 16) | a);
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  PutU32(&ihdr, static_cast<uint32_t>(width));
  PutU32(&ihdr, static_cast<uint32_t>(height));
  ihdr += std::string{8, 2, 0, 0, 0};  // 8-bit, RGB, deflate, no filter, no interlace
  Chunk(&png, "IHDR", ihdr);
  Chunk(&png, "IDAT", z);
  Chunk(&png, "IEND", "");
  return png;
}

std::string RenderRiskFieldSvg(const RiskScene& scene, const std::vector<double>& sigmas,
                               int resolution) {
  resolution = std::clamp(resolution, 8, 512);
  const double panel = 300, gap = 24, left = 20, top = 52;
  const double e = scene.half_extent;
  std::vector<std::vector<double>> fields;
  double hi = 0.0;
  for (double sigma : sigmas) {
    std::vector<double> f(static_cast<size_t>(resolution) * resolution);
    for (int row = 0; row < resolution; ++row) {
      for (int col = 0; col < resolution; ++col) {
        const Eigen::Vector2d p(-e + (col + 0.5) * 2 * e / resolution,
                                e - (row + 0.5) * 2 * e / resolution);
        f[static_cast<size_t>(row) * resolution + col] = RiskAt(scene, p, sigma);
        hi = std::max(hi, f[static_cast<size_t>(row) * resolution + col]);
      }
    }
    fields.push_back(std::move(f));
  }
  const double w = left + sigmas.size() * (panel + gap) + 60, h = top + panel + 70;
  Svg svg(w, h);
  svg.Rect(0, 0, w, h, "#ffffff");
  svg.Text(w / 2, 22,
           absl::StrFormat("risk field C(sigma) for a robot at each point, %zu humans "
                           "(colour 0 .. %.2f)",
                           scene.positions.size(), hi),
           14, "middle", "font-weight=\"bold\"");
  const double scale = panel / (2 * e);
  for (size_t s = 0; s < sigmas.size(); ++s) {
    std::vector<uint8_t> rgb;
    double panel_max = 0.0;
    for (double v : fields[s]) {
      panel_max = std::max(panel_max, v);
      const std::string hex = ColorMap(hi > 0 ? v / hi : 0.0);
      for (int c = 0; c < 3; ++c) {
        rgb.push_back(static_cast<uint8_t>(std::stoi(hex.substr(1 + 2 * c, 2), nullptr, 16)));
      }
    }
    const double ox = left + s * (panel + gap);
    svg.Raw(absl::StrCat("<image x=\"", Num(ox), "\" y=\"", Num(top), "\" width=\"", Num(panel),
                         "\" height=\"", Num(panel),
                         "\" preserveAspectRatio=\"none\" href=\"data:image/png;base64,",
                         absl::Base64Escape(EncodePng(resolution, resolution, rgb)), "\"/>\n"));
    svg.Rect(ox, top, panel, panel, "none", "stroke=\"#666\"");
    for (size_t i = 0; i < scene.positions.size(); ++i) {
      const double x = ox + (scene.positions[i].x() + e) * scale;
      const double y = top + (e - scene.positions[i].y()) * scale;
      if (x < ox || x > ox + panel || y < top || y > top + panel) continue;
      svg.Circle(x, y, scene.radii[i] * scale, "none", "stroke=\"#fff\" stroke-width=\"1.5\"");
      const Eigen::Vector2d v = scene.velocities[i];
      svg.Line(x, y, x + v.x() * scale, y - v.y() * scale, "#ffffff", 1.5);
    }
    svg.Text(ox + panel / 2, top - 8,
             absl::StrFormat("sigma = %g (max %.2f)", sigmas[s], panel_max), 12, "middle");
  }
  // Colour bar.
  const double bx = left, by = top + panel + 24, bw = std::min(400.0, w - 2 * left);
  for (int i = 0; i < 50; ++i) {
    svg.Rect(bx + bw * i / 50.0, by, bw / 50.0 + 0.5, 12, ColorMap(i / 49.0));
  }
  svg.Text(bx, by + 28, "0", 11);
  svg.Text(bx + bw, by + 28, absl::StrFormat("%.2f", hi), 11, "end");
  svg.Text(bx + bw + 10, by + 11,
           absl::StrFormat("C = sum over humans in sensor range of speed x exp(-d^2 / 2 sigma^2); "
                           "arrows: velocity (1 s); square: %.0f m across",
                           2 * e),
           11);
  return svg.str();
}

}  // namespace crowdrl::experiments
