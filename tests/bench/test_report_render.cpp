// Renders report.html in headless Chromium (Debian package chromium) and checks the
// screenshot shows the figures, not a blank page. Skips when Chromium is not installed.
#include <gtest/gtest.h>

#include <array>
#include <cstdlib>
#include <fstream>
#include <map>

#include "html_fixture.hpp"
#include "test_support.hpp"
#include "sail/bench/report.hpp"

#ifdef SAIL_HAVE_PNG
#include <png.h>
#endif

namespace sail::bench {
namespace {

// CHROMIUM names another binary (e.g. chromium-browser); default: chromium on the PATH.
std::string chromium_binary() {
  const char* env = std::getenv("CHROMIUM");
  return env && *env ? env : "chromium";
}

bool installed(const std::string& program) {
  return sail::test::run("command -v '" + program + "'").status == 0;
}

TEST(BenchReportRender, ChromiumDrawsTheFigures) {
  const std::string chromium = chromium_binary();
  if (!installed(chromium))
    GTEST_SKIP() << chromium << " is not installed (Debian package chromium): report.html render check skipped";

  sail::test::TempDir dir;
  const auto samples = test::morning_like_run();
  HtmlOptions opt;
  opt.gantries = test::half_mile_gantries();
  AnalysisConfig cfg;
  cfg.gantry_mile_markers = gantry_mile_markers(opt.gantries);
  RunInfo info;
  info.scenario = "i24_morning";
  std::ofstream(dir / "report.html") << make_report_html(info, analyse(samples, cfg), samples, opt);

  // Its own profile directory, so parallel tests and a desktop Chromium do not collide.
  const std::string cmd = "timeout 120 '" + chromium + "' --headless --no-sandbox --disable-gpu --hide-scrollbars" +
                          " --no-first-run --user-data-dir='" + (dir / "profile") + "' --window-size=1040,2400" +
                          " --screenshot='" + (dir / "shot.png") + "' 'file://" + (dir / "report.html") + "'";
  const sail::test::RunResult r = sail::test::run(cmd);
  ASSERT_EQ(r.status, 0) << cmd << "\n" << r.err;
  const std::string png = sail::test::slurp(dir / "shot.png");
  ASSERT_GT(png.size(), 8u) << r.err;
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));

#ifdef SAIL_HAVE_PNG
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  ASSERT_NE(png_image_begin_read_from_file(&image, (dir / "shot.png").c_str()), 0) << image.message;
  image.format = PNG_FORMAT_RGB;
  std::vector<png_byte> pixels(PNG_IMAGE_SIZE(image));
  ASSERT_NE(png_image_finish_read(&image, nullptr, pixels.data(), 0, nullptr), 0) << image.message;
  EXPECT_EQ(image.width, 1040u);
  EXPECT_EQ(image.height, 2400u);
  std::size_t not_white = 0;
  std::map<std::array<int, 3>, std::size_t> colours;
  for (std::size_t i = 0; i + 2 < pixels.size(); i += 3) {
    const std::array<int, 3> c{pixels[i], pixels[i + 1], pixels[i + 2]};
    if (c != std::array<int, 3>{255, 255, 255}) ++not_white;
    ++colours[c];
  }
  const std::size_t total = pixels.size() / 3;
  EXPECT_GT(not_white, total / 20) << "the page is (nearly) blank";
  // Solid fills that only the figures have: the ego blue (variability bars, nominal lane)
  // and the CBF red (its lane), a few thousand pixels each at least.
  EXPECT_GT((colours[{0x1f, 0x77, 0xb4}]), 5000u);
  EXPECT_GT((colours[{0xd6, 0x27, 0x28}]), 200u);
  EXPECT_GT((colours[{0x94, 0x67, 0xbd}]), 5000u);  // the pilot's bars
#else
  // Without libpng: a rendered page with four figures compresses far worse than a blank one.
  EXPECT_GT(png.size(), 40000u) << "the screenshot looks blank";
#endif
}

}  // namespace
}  // namespace sail::bench
