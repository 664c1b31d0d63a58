#include "common/sim/render.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include <cairo-svg.h>
#include <cairo.h>
#include <fmt/format.h>

#include "common/error.h"

namespace skysep::sim {
namespace {

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Earth metres to picture units, north up.
struct View {
  double min_x, max_y, scale, margin;
  double X(double x) const { return margin + (x - min_x) * scale; }
  double Y(double y) const { return margin + (max_y - y) * scale; }
};

void HsvColour(cairo_t* cr, int i, int n, double alpha) {
  const double h = std::fmod(i * 0.61803398875, 1.0) * 6.0;
  const double c = 0.75, x = c * (1 - std::abs(std::fmod(h, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  if (h < 1) {
    r = c;
    g = x;
  } else if (h < 2) {
    r = x;
    g = c;
  } else if (h < 3) {
    g = c;
    b = x;
  } else if (h < 4) {
    g = x;
    b = c;
  } else if (h < 5) {
    r = x;
    b = c;
  } else {
    r = c;
    b = x;
  }
  (void)n;
  cairo_set_source_rgba(cr, r + 0.1, g + 0.1, b + 0.1, alpha);
}

void Draw(cairo_t* cr, const EnvParams& p, const Scene& s, const std::vector<Scene>& traj,
          const RenderOptions& o) {
  const int n = s.num_aircraft();
  const double size = o.size_px;
  const double heading_len_m = 12000.0;
  const double target_len_m = 25000.0;

  // Extent: airspace, aircraft, trajectories, and the drawn lines.
  double min_x = INFINITY, max_x = -INFINITY, min_y = INFINITY, max_y = -INFINITY;
  const auto extend = [&](double x, double y) {
    min_x = std::min(min_x, x);
    max_x = std::max(max_x, x);
    min_y = std::min(min_y, y);
    max_y = std::max(max_y, y);
  };
  for (const Vec2& v : s.airspace.vertices) extend(v.x(), v.y());
  const double pad = std::max(p.separation_m / 2, target_len_m);
  for (int i = 0; i < n; ++i) {
    extend(s.x[i] - pad, s.y[i] - pad);
    extend(s.x[i] + pad, s.y[i] + pad);
  }
  for (const Scene& t : traj) {
    for (int i = 0; i < t.num_aircraft(); ++i) extend(t.x[i], t.y[i]);
  }
  const double margin = 40;
  const double span = std::max(max_x - min_x, max_y - min_y);
  View view{min_x - (span - (max_x - min_x)) / 2, max_y + (span - (max_y - min_y)) / 2,
            (size - 2 * margin) / span, margin};

  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);

  // Airspace.
  if (!s.airspace.vertices.empty()) {
    cairo_new_path(cr);
    for (const Vec2& v : s.airspace.vertices) cairo_line_to(cr, view.X(v.x()), view.Y(v.y()));
    cairo_close_path(cr);
    cairo_set_source_rgb(cr, 0.93, 0.95, 0.98);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.35, 0.4, 0.5);
    cairo_set_line_width(cr, 1.5);
    cairo_stroke(cr);
  }

  // Trajectories.
  if (!traj.empty()) {
    cairo_set_line_width(cr, 1.2);
    for (int i = 0; i < n; ++i) {
      HsvColour(cr, i, n, 0.8);
      cairo_move_to(cr, view.X(s.x[i]), view.Y(s.y[i]));
      for (const Scene& t : traj) cairo_line_to(cr, view.X(t.x[i]), view.Y(t.y[i]));
      cairo_stroke(cr);
      const Scene& last = traj.back();
      cairo_arc(cr, view.X(last.x[i]), view.Y(last.y[i]), 2.5, 0, 2 * M_PI);
      cairo_fill(cr);
    }
  }

  // Aircraft: protected zone, target direction (dotted), heading (thick).
  for (int i = 0; i < n; ++i) {
    bool conflict = false;
    for (int j = 0; j < n && !conflict; ++j) {
      conflict = j != i && std::hypot(s.x[i] - s.x[j], s.y[i] - s.y[j]) < p.separation_m;
    }
    const double cx = view.X(s.x[i]), cy = view.Y(s.y[i]);
    cairo_new_path(cr);
    cairo_arc(cr, cx, cy, p.separation_m / 2 * view.scale, 0, 2 * M_PI);
    if (conflict) {
      cairo_set_source_rgba(cr, 0.85, 0.1, 0.1, 0.18);
    } else {
      cairo_set_source_rgba(cr, 0.1, 0.3, 0.8, 0.10);
    }
    cairo_fill_preserve(cr);
    cairo_set_line_width(cr, 1.0);
    if (conflict) {
      cairo_set_source_rgb(cr, 0.8, 0.1, 0.1);
    } else {
      cairo_set_source_rgb(cr, 0.15, 0.3, 0.7);
    }
    cairo_stroke(cr);

    const double bearing = Bearing(s.x[i], s.y[i], s.target_x[i], s.target_y[i]);
    const double dashes[] = {2.0, 3.0};
    cairo_set_dash(cr, dashes, 2, 0);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, 1.0);
    cairo_move_to(cr, cx, cy);
    cairo_line_to(cr, view.X(s.x[i] + target_len_m * std::sin(bearing)),
                  view.Y(s.y[i] + target_len_m * std::cos(bearing)));
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);

    cairo_set_source_rgb(cr, 0.05, 0.05, 0.1);
    cairo_set_line_width(cr, 2.5);
    cairo_move_to(cr, cx, cy);
    cairo_line_to(cr, view.X(s.x[i] + heading_len_m * std::sin(s.track[i])),
                  view.Y(s.y[i] + heading_len_m * std::cos(s.track[i])));
    cairo_stroke(cr);
    cairo_arc(cr, cx, cy, 3.0, 0, 2 * M_PI);
    cairo_fill(cr);
  }

  // Title and a 20 km scale bar.
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 16);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_move_to(cr, margin, 26);
  cairo_show_text(cr, o.title.c_str());
  cairo_set_font_size(cr, 12);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_move_to(cr, margin, size - 14);
  const std::string legend = fmt::format(
      "circles: protected zone (radius {:.2f} km, red = in conflict); thick: heading; dotted: "
      "direction to target{}",
      p.separation_m / 2000.0, traj.empty() ? "" : "; thin: trajectories");
  cairo_show_text(cr, legend.c_str());
  cairo_set_source_rgb(cr, 0, 0, 0);
  const double bar = 20000.0 * view.scale;
  cairo_set_line_width(cr, 3);
  cairo_move_to(cr, size - margin - bar, size - 18);
  cairo_line_to(cr, size - margin, size - 18);
  cairo_stroke(cr);
  cairo_set_font_size(cr, 13);
  cairo_move_to(cr, size - margin - bar, size - 24);
  cairo_show_text(cr, "20 km");
}

}  // namespace

void RenderScene(const EnvParams& params, const Scene& scene, const std::vector<Scene>& trajectory,
                 const RenderOptions& options, const std::string& path) {
  const bool png = EndsWith(path, ".png");
  const bool svg = EndsWith(path, ".svg");
  if (!png && !svg) {
    throw Error(ErrorCode::kInvalidArgument, "--out = '" + path + "': must end in .png or .svg");
  }
  const double size = options.size_px;
  cairo_surface_t* surface =
      png ? cairo_image_surface_create(CAIRO_FORMAT_ARGB32, options.size_px, options.size_px)
          : cairo_svg_surface_create(path.c_str(), size, size);
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> guard(surface,
                                                                           cairo_surface_destroy);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    throw Error(ErrorCode::kIo, "cannot create '" + path +
                                    "': " + cairo_status_to_string(cairo_surface_status(surface)));
  }
  cairo_t* cr = cairo_create(surface);
  Draw(cr, params, scene, trajectory, options);
  cairo_destroy(cr);
  cairo_surface_flush(surface);
  cairo_status_t st = CAIRO_STATUS_SUCCESS;
  if (png) {
    st = cairo_surface_write_to_png(surface, path.c_str());
  } else {
    cairo_surface_finish(surface);
    st = cairo_surface_status(surface);
  }
  if (st != CAIRO_STATUS_SUCCESS) {
    throw Error(ErrorCode::kIo, "cannot write '" + path + "': " + cairo_status_to_string(st));
  }
}

std::vector<uint8_t> RenderSceneRgb(const EnvParams& params, const Scene& scene,
                                    const std::vector<Scene>& trajectory,
                                    const RenderOptions& options) {
  const int n = options.size_px;
  if (n < 16 || n > 8192) {
    throw Error(ErrorCode::kInvalidArgument,
                "render size = " + std::to_string(n) + " px: must be in [16, 8192]");
  }
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, n, n);
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> guard(surface,
                                                                           cairo_surface_destroy);
  if (cairo_surface_status(surface) != CAIRO_STATUS_SUCCESS) {
    throw Error(ErrorCode::kIo, std::string("cannot create an image: ") +
                                    cairo_status_to_string(cairo_surface_status(surface)));
  }
  cairo_t* cr = cairo_create(surface);
  Draw(cr, params, scene, trajectory, options);
  cairo_destroy(cr);
  cairo_surface_flush(surface);
  // RGB24 keeps each pixel in a native-endian uint32 as 0x00RRGGBB.
  const unsigned char* data = cairo_image_surface_get_data(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  std::vector<uint8_t> rgb(static_cast<size_t>(n) * n * 3);
  for (int y = 0; y < n; ++y) {
    const auto* row = reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(y) * stride);
    uint8_t* out = rgb.data() + static_cast<size_t>(y) * n * 3;
    for (int x = 0; x < n; ++x) {
      out[3 * x] = static_cast<uint8_t>(row[x] >> 16);
      out[3 * x + 1] = static_cast<uint8_t>(row[x] >> 8);
      out[3 * x + 2] = static_cast<uint8_t>(row[x]);
    }
  }
  return rgb;
}

}  // namespace skysep::sim

namespace skysep::sim {
namespace {

// A 1, 2 or 5 times a power of ten near range / 5: readable tick spacing.
double TickStep(double range) {
  const double raw = range / 5.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  return (f < 1.5 ? 1 : f < 3.5 ? 2 : f < 7.5 ? 5 : 10) * mag;
}

std::string TickLabel(double v, double step) {
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  return fmt::format("{:.{}f}", std::abs(v) < step * 1e-6 ? 0.0 : v, decimals);
}

// One measure against the episode: thin, per episode at x = its 0-based index; thick, the mean
// of the `window` episodes starting at x (the report's convention). `nonnegative` series keep
// the axis at or above 0.
void Panel(cairo_t* cr, double x0, double y0, double w, double h, const std::vector<double>& v,
           int window, const char* label, bool nonnegative) {
  const size_t n = v.size();
  double lo = INFINITY, hi = -INFINITY;
  for (double x : v) {
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  if (n == 0) lo = 0, hi = 1;
  if (!(hi > lo)) {
    lo -= 1;
    hi += 1;
  }
  const double pad = 0.05 * (hi - lo);
  lo -= pad;
  hi += pad;
  if (nonnegative) lo = std::max(lo, 0.0);
  const double xmax = n > 1 ? static_cast<double>(n - 1) : 1.0;
  const auto X = [&](double i) { return x0 + i / xmax * w; };
  const auto Y = [&](double y) { return y0 + h - (y - lo) / (hi - lo) * h; };
  cairo_set_source_rgb(cr, 0.97, 0.97, 0.97);
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_fill(cr);
  cairo_set_font_size(cr, 12);
  const double ystep = TickStep(hi - lo);
  for (double y = std::ceil(lo / ystep) * ystep; y <= hi + 1e-9 * ystep; y += ystep) {
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_set_line_width(cr, 0.6);
    cairo_move_to(cr, x0, Y(y));
    cairo_line_to(cr, x0 + w, Y(y));
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    const std::string t = TickLabel(y, ystep);
    cairo_text_extents_t ext;
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_move_to(cr, x0 - 6 - ext.x_advance, Y(y) + 4);
    cairo_show_text(cr, t.c_str());
  }
  const double xstep = std::max(1.0, TickStep(xmax));
  for (double x = 0; x <= xmax + 1e-9; x += xstep) {
    cairo_set_source_rgb(cr, 0.85, 0.85, 0.85);
    cairo_set_line_width(cr, 0.6);
    cairo_move_to(cr, X(x), y0);
    cairo_line_to(cr, X(x), y0 + h);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    const std::string t = TickLabel(x, xstep);
    cairo_text_extents_t ext;
    cairo_text_extents(cr, t.c_str(), &ext);
    cairo_move_to(cr, X(x) - ext.x_advance / 2, y0 + h + 15);
    cairo_show_text(cr, t.c_str());
  }
  cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, x0, y0, w, h);
  cairo_stroke(cr);
  cairo_set_source_rgba(cr, 0.2, 0.4, 0.8, 0.35);
  cairo_set_line_width(cr, 0.8);
  for (size_t i = 0; i < n; ++i) {
    if (i == 0)
      cairo_move_to(cr, X(0), Y(v[0]));
    else
      cairo_line_to(cr, X(static_cast<double>(i)), Y(v[i]));
  }
  cairo_stroke(cr);
  const std::vector<double> avg = RollingMean(v, std::min<int>(window, static_cast<int>(n)));
  cairo_set_source_rgb(cr, 0.75, 0.1, 0.1);
  cairo_set_line_width(cr, 2.2);
  for (size_t i = 0; i < avg.size(); ++i) {
    const double xi = X(static_cast<double>(i));
    if (i == 0)
      cairo_move_to(cr, xi, Y(avg[i]));
    else
      cairo_line_to(cr, xi, Y(avg[i]));
  }
  cairo_stroke(cr);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, 14);
  cairo_move_to(cr, x0 + 8, y0 + 18);
  cairo_show_text(cr, label);
}

}  // namespace

void RenderLearningCurves(const std::vector<EpisodeMetrics>& episodes, const std::string& title,
                          int window, const std::string& path,
                          const std::vector<CurveMark>& marks) {
  const int w = 1000, h = 900;
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, w, h);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 16);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_move_to(cr, 80, 28);
  cairo_show_text(cr, title.c_str());
  std::vector<double> r, in, d;
  for (const auto& e : episodes) {
    r.push_back(e.reward);
    in.push_back(e.intrusions);
    d.push_back(e.drift_deg);
  }
  const double ph = 236;
  const int shown = std::min<int>(window, static_cast<int>(episodes.size()));
  Panel(cr, 80, 50, w - 110, ph, r, window, "reward per episode (sum of mean r_i)", false);
  Panel(cr, 80, 50 + ph + 40, w - 110, ph, in, window, "intrusion time-steps per aircraft", true);
  Panel(cr, 80, 50 + 2 * (ph + 40), w - 110, ph, d, window, "mean |drift|, degrees", true);
  // Marks: the same x as the panels' (episode index over 0 .. n-1).
  const double xmax = episodes.size() > 1 ? static_cast<double>(episodes.size() - 1) : 1.0;
  const double dashes[] = {6.0, 4.0};
  double label_y = 50 + 32;
  for (const CurveMark& m : marks) {
    if (m.episode < 0 || static_cast<double>(m.episode) > xmax) continue;
    const double x = 80 + static_cast<double>(m.episode) / xmax * (w - 110);
    const bool refill = m.label.rfind("refill", 0) == 0;
    cairo_set_source_rgb(cr, refill ? 0.85 : 0.2, refill ? 0.45 : 0.2, refill ? 0.0 : 0.2);
    cairo_set_line_width(cr, 1.2);
    cairo_set_dash(cr, dashes, 2, 0);
    cairo_move_to(cr, x, 50);
    cairo_line_to(cr, x, 50 + 3 * ph + 2 * 40);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_font_size(cr, 11);
    cairo_move_to(cr, x + 3, label_y);
    cairo_show_text(cr, m.label.c_str());
    label_y = label_y > 50 + ph - 20 ? 50 + 32 : label_y + 13;
  }
  cairo_set_font_size(cr, 12);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_move_to(cr, 80, h - 12);
  cairo_show_text(cr, fmt::format("x: episode, 0-based. Thin: each episode. Thick: the mean of "
                                  "the {} episodes starting at x (as skysep report's tables and "
                                  "figures).",
                                  shown)
                          .c_str());
  cairo_destroy(cr);
  const cairo_status_t st = cairo_surface_write_to_png(surface, path.c_str());
  cairo_surface_destroy(surface);
  if (st != CAIRO_STATUS_SUCCESS) {
    throw Error(ErrorCode::kIo, "cannot write '" + path + "': " + cairo_status_to_string(st));
  }
}

}  // namespace skysep::sim
