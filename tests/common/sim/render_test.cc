#include "common/sim/render.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "common/error.h"
#include "common/sim/scenario.h"
#include "tests/common/sim/sim_test_util.h"

namespace skysep::sim {
namespace {

std::string Head(const std::filesystem::path& p, size_t n) {
  std::ifstream in(p, std::ios::binary);
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  return s;
}

TEST(RenderTest, PixelsAreTheSceneOnWhite) {
  const EnvParams p = testing::Params(pb::PAPER);
  Rng rng(1);
  const Scene s = GenerateScenario(p, &rng);
  const std::vector<uint8_t> rgb = RenderSceneRgb(p, s, {}, {"", 64});
  ASSERT_EQ(rgb.size(), 64u * 64u * 3u);
  EXPECT_EQ(rgb[0], 255);  // the top-left corner is background
  EXPECT_EQ(rgb[1], 255);
  EXPECT_EQ(rgb[2], 255);
  size_t coloured = 0;
  for (size_t k = 0; k + 2 < rgb.size(); k += 3)
    coloured += !(rgb[k] == rgb[k + 1] && rgb[k + 1] == rgb[k + 2]);
  EXPECT_GT(coloured, 20u);  // aircraft and the airspace's fill are in colour
  EXPECT_THROW(RenderSceneRgb(p, s, {}, {"", 8}), Error);
}

TEST(RenderTest, WritesPngAndSvg) {
  const EnvParams p = testing::Params(pb::PAPER);
  Rng rng(1);
  const Scene s = GenerateScenario(p, &rng);
  const auto dir = std::filesystem::temp_directory_path();
  const auto png = dir / ("skysep_render_" + std::to_string(::getpid()) + ".png");
  const auto svg = dir / ("skysep_render_" + std::to_string(::getpid()) + ".svg");
  RenderScene(p, s, {s}, {"test", 400}, png.string());
  RenderScene(p, s, {}, {"test", 400}, svg.string());
  EXPECT_EQ(Head(png, 8), "\x89PNG\r\n\x1a\n");
  EXPECT_NE(Head(svg, 200).find("<svg"), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(png), 1000u);
  std::filesystem::remove(png);
  std::filesystem::remove(svg);
}

TEST(RenderTest, UnknownExtensionIsRefused) {
  const EnvParams p = testing::Params(pb::PAPER, 1);
  const Scene s = testing::MakeScene({{0, 0, 0, 200, 0, 1e5}});
  try {
    RenderScene(p, s, {}, {}, "/tmp/x.jpg");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("must end in .png or .svg"), std::string::npos);
  }
}

}  // namespace
}  // namespace skysep::sim
