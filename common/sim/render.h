// Pictures of scenarios, like the paper's Figure 4, drawn with cairo.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/sim/params.h"
#include "common/sim/scene.h"

namespace skysep::sim {

struct RenderOptions {
  std::string title;   // drawn at the top
  int size_px = 1000;  // width and height of a PNG; SVG uses the same units
};

// Draws the airspace, each aircraft of `scene` with its protected zone (radius separation/2,
// red when in conflict), heading line and a dotted line towards its target, plus, when
// `trajectory` is not empty, each aircraft's path through those later states. The format
// follows the extension of `path` (.png or .svg). Throws Error(kInvalidArgument) for another
// extension and Error(kIo) when the file cannot be written.
void RenderScene(const EnvParams& params, const Scene& scene, const std::vector<Scene>& trajectory,
                 const RenderOptions& options, const std::string& path);

// The same picture as pixels: size_px x size_px rows of (R, G, B), row-major, top row first.
std::vector<uint8_t> RenderSceneRgb(const EnvParams& params, const Scene& scene,
                                    const std::vector<Scene>& trajectory,
                                    const RenderOptions& options);

}  // namespace skysep::sim

#include "common/sim/metrics.h"

namespace skysep::sim {

// A vertical mark on learning curves: before episode `episode` (0-based), labelled.
struct CurveMark {
  int64_t episode = 0;
  std::string label;
};

// Learning curves as a PNG: reward, intrusions and drift per episode (thin) with their
// `window`-episode rolling mean (thick), one panel each, and `marks` as dashed vertical lines
// across every panel. Throws Error(kIo) on write failure.
void RenderLearningCurves(const std::vector<EpisodeMetrics>& episodes, const std::string& title,
                          int window, const std::string& path,
                          const std::vector<CurveMark>& marks = {});

}  // namespace skysep::sim
