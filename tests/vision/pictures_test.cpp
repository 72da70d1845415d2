// Pictures of results (efg/vision/image.hpp): colour maps with a colour bar, units, axes and a
// diverging scale for signed fields; overlay legends and particle markers.
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "efg/vision/image.hpp"
#include "support/fpe_guard.hpp"

namespace {

namespace fs = std::filesystem;
namespace vision = efg::vision;
using efg::Index;
using ::testing::HasSubstr;

class Pictures : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("efg_pictures_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

private:
  fs::path dir_;
};

// A field rising from lo at the left to hi at the right, every pixel inside.
struct Ramp {
  Eigen::ArrayXXd values;
  vision::Mask mask;
  Ramp(Index rows, Index cols, double lo, double hi)
      : values(rows, cols), mask(vision::Mask::Constant(rows, cols, true)) {
    for (Index c = 0; c < cols; ++c) values.col(c).setConstant(lo + (hi - lo) * c / (cols - 1.0));
  }
};

int sum(const cv::Vec3b& p) { return p[0] + p[1] + p[2]; }

TEST_F(Pictures, SequentialBarIsMonotoneAndSignedRangeTurnsDiverging) {
  // Viridis brightens from lo to hi: the bar's brightness falls from its top (hi) row down.
  const Ramp positive(20, 30, 0.0, 2.0);
  vision::ColourMapOptions options;
  options.title = "E_rr [-]";
  vision::save_colour_map(path("sequential.png"), positive.values, positive.mask, 0.0, 2.0, options);
  cv::Mat out = cv::imread(path("sequential.png"), cv::IMREAD_COLOR);
  auto layout = vision::detail::colour_map_layout(20, 30, 0.0, 2.0, options);
  ASSERT_EQ(out.size(), layout.canvas);
  int mid = layout.bar.x + layout.bar.width / 2;
  for (int r = layout.bar.y + 8; r < layout.bar.y + layout.bar.height; r += 8)
    EXPECT_LE(sum(out.at<cv::Vec3b>(r, mid)), sum(out.at<cv::Vec3b>(r - 8, mid))) << "bar row " << r;
  EXPECT_LT(sum(out.at<cv::Vec3b>(layout.bar.y + layout.bar.height - 1, mid)), 200) << "lo end is dark";

  // lo < 0 < hi: white at zero on the bar and in the field, blue below, red above.
  const Ramp signed_field(20, 41, -1.0, 1.0);
  vision::save_colour_map(path("diverging.png"), signed_field.values, signed_field.mask, -1.0, 1.0, options);
  out = cv::imread(path("diverging.png"), cv::IMREAD_COLOR);
  layout = vision::detail::colour_map_layout(20, 41, -1.0, 1.0, options);
  mid = layout.bar.x + layout.bar.width / 2;
  const cv::Mat map = out(layout.map);
  const cv::Vec3b zero = map.at<cv::Vec3b>(10, 4 * 20 + 1), negative = map.at<cv::Vec3b>(10, 1),
                  positive_end = map.at<cv::Vec3b>(10, 4 * 40 + 1);
  EXPECT_EQ(zero, cv::Vec3b(255, 255, 255)) << "white at zero";
  EXPECT_GT(negative[0], negative[2] + 60) << "blue below zero (BGR)";
  EXPECT_GT(positive_end[2], positive_end[0] + 60) << "red above zero";
  const int bar_zero = layout.bar.y + (layout.bar.height - 1) / 2;
  EXPECT_GE(sum(out.at<cv::Vec3b>(bar_zero, mid)), 3 * 250) << "bar white at zero";
  // Along the bar, colour deepens (brightness falls) away from zero in both directions.
  for (int r = bar_zero - 8; r >= layout.bar.y; r -= 8)
    EXPECT_LE(sum(out.at<cv::Vec3b>(r, mid)), sum(out.at<cv::Vec3b>(r + 8, mid))) << "above zero, row " << r;
  for (int r = bar_zero + 8; r < layout.bar.y + layout.bar.height; r += 8)
    EXPECT_LE(sum(out.at<cv::Vec3b>(r, mid)), sum(out.at<cv::Vec3b>(r - 8, mid))) << "below zero, row " << r;

  // Asked for, a signed range can stay sequential.
  options.colours = vision::ColourScale::sequential;
  vision::save_colour_map(path("forced.png"), signed_field.values, signed_field.mask, -1.0, 1.0, options);
  out = cv::imread(path("forced.png"), cv::IMREAD_COLOR);
  EXPECT_NE(out(layout.map).at<cv::Vec3b>(10, 4 * 20 + 1), cv::Vec3b(255, 255, 255));
}

TEST_F(Pictures, DivergingScaleIsSymmetricForALopsidedRange) {
  // [-0.1, 0.6]: -0.1 and +0.1 get equally deep colours, so -0.1 stays pale.
  const vision::detail::ColourScaleMap colour(-0.1, 0.6, vision::ColourScale::automatic);
  ASSERT_TRUE(colour.diverging());
  EXPECT_EQ(colour(0.0), cv::Vec3b(255, 255, 255));
  EXPECT_NEAR(sum(colour(-0.1)), sum(colour(0.1)), 20);
  EXPECT_LT(sum(colour(0.6)), sum(colour(0.3)));
  EXPECT_FALSE(vision::detail::ColourScaleMap(0.0, 1.0, vision::ColourScale::automatic).diverging());
}

TEST_F(Pictures, BarLabelsTheEndsAndRoundValuesTopDown) {
  const auto ticks = vision::detail::bar_ticks(-1991, 1991, 5, cv::Rect(0, 10, 16, 240));
  std::vector<std::string> texts;
  for (const auto& t : ticks) texts.push_back(t.text);
  EXPECT_THAT(texts, ::testing::ElementsAre("1991", "1000", "0", "-1000", "-1991"));
  EXPECT_EQ(ticks.front().at, 10);
  EXPECT_EQ(ticks.back().at, 249);
  EXPECT_EQ(ticks[2].at, 10 + 120);  // zero mid-bar (row 119.5 rounded up)
  // A short bar keeps the ends and drops what would overlap them.
  EXPECT_EQ(vision::detail::bar_ticks(0, 1, 5, cv::Rect(0, 0, 16, 20)).size(), 2u);
}

TEST_F(Pictures, TitleAndAxesAddMarginsWithTicks) {
  const Ramp field(24, 96, -2.0, 2.0);
  vision::ColourMapOptions plain, framed;
  plain.scale = framed.scale = 2;
  framed.title = "sigma_xx [MPa]";
  framed.axes = vision::FieldAxes{0.5, {0.25, 5.75}, true, "mm"};
  const auto a = vision::detail::colour_map_layout(24, 96, -2, 2, plain);
  const auto b = vision::detail::colour_map_layout(24, 96, -2, 2, framed);
  EXPECT_GT(b.map.y, a.map.y) << "room for the title";
  EXPECT_GT(b.map.x, a.map.x + 20) << "room for the y ticks and label";
  EXPECT_GT(b.canvas.height - b.map.y - b.map.height, 25) << "room for the x ticks and label";
  vision::save_colour_map(path("axes.png"), field.values, field.mask, -2, 2, framed);
  const cv::Mat out = cv::imread(path("axes.png"), cv::IMREAD_COLOR);
  ASSERT_EQ(out.size(), b.canvas);
  // x runs 0 .. 48 mm: round ticks every 10 mm, the first at the map's left edge.
  const auto ticks = vision::detail::x_ticks(*framed.axes, 96, 2, b.map.x);
  ASSERT_GE(ticks.size(), 4u);
  EXPECT_EQ(ticks.front().text, "0");
  EXPECT_EQ(ticks[1].text, "10");
  EXPECT_EQ(out.at<cv::Vec3b>(b.map.y + b.map.height + 1, ticks[1].at), cv::Vec3b(0, 0, 0)) << "tick mark";
  // y_up: row 0 (the top) is y = 5.75, so the smallest value's tick is the lowest.
  const auto y = vision::detail::y_ticks(*framed.axes, 24, 2, b.map.y);
  ASSERT_GE(y.size(), 2u);
  EXPECT_LT(y.front().value, y.back().value);
  EXPECT_GT(y.front().at, y.back().at);
  // Text was written: dark pixels in the title band and the bottom margin.
  EXPECT_LT(cv::mean(out(cv::Rect(b.map.x, 0, 60, b.map.y)))[0], 250.0);
  EXPECT_LT(cv::mean(out(cv::Rect(b.map.x, b.map.y + b.map.height + 6, b.map.width, 20)))[0], 254.0);
}

TEST_F(Pictures, ColourMapBadInputNamesTheValue) {
  efg::test::FpeTrapsOff guard;
  const Ramp field(4, 6, 0, 1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto message = [&](auto call) {
    try {
      call();
    } catch (const efg::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message([&] { vision::save_colour_map(path("m.png"), Eigen::ArrayXXd(0, 0), vision::Mask(0, 0), 0, 1); }),
              HasSubstr("values are 0 x 0, expected a non-empty field"));
  EXPECT_THAT(message([&] { vision::save_colour_map(path("m.png"), field.values, field.mask, 2, 1); }),
              HasSubstr("range [2, 1], expected finite lo < hi"));
  EXPECT_THAT(message([&] { vision::save_colour_map(path("m.png"), field.values, field.mask, nan, 1); }),
              HasSubstr("range [nan, 1]"));
  EXPECT_THAT(message([&] { vision::save_colour_map(path("m.png"), field.values, vision::Mask(4, 5), 0, 1); }),
              HasSubstr("mask 4 x 5, expected one size"));
  vision::ColourMapOptions options;
  options.bar_ticks = 1;
  EXPECT_THAT(message([&] { vision::save_colour_map(path("m.png"), field.values, field.mask, 0, 1, options); }),
              HasSubstr("bar_ticks = 1, expected 2..20"));
  options = {};
  options.axes = vision::FieldAxes{0.0};
  EXPECT_THAT(message([&] { vision::save_colour_map(path("m.png"), field.values, field.mask, 0, 1, options); }),
              HasSubstr("axes pixel_size = 0, expected finite > 0"));
  EXPECT_FALSE(fs::exists(path("m.png")));
}

TEST_F(Pictures, LegendBoxListsEachLabelOnceWithItsSwatch) {
  const Eigen::ArrayXXd img = Eigen::ArrayXXd::Constant(40, 60, 0.5);
  vision::OverlayCurve contour;
  contour.points = {{5, 5}, {50, 5}, {50, 30}, {5, 30}};
  contour.colour = {0, 200, 0};
  contour.label = "final snake";
  std::vector<vision::OverlayCurve> curves{contour};
  for (int k = 0; k < 5; ++k) {  // one curve per node, one legend entry
    vision::OverlayCurve node;
    node.points = {{10.0 + 8 * k, 18}};
    node.closed = false;
    node.colour = {255, 220, 0};
    node.thickness = 0;
    node.marker_radius = 4;
    node.label = "particles";
    curves.push_back(node);
  }
  EXPECT_EQ(vision::detail::legend_entries(curves).size(), 2u);

  vision::OverlayCurve unlabelled = contour;
  unlabelled.label.clear();
  vision::save_overlay(path("unlabelled.png"), img, {unlabelled}, 3);
  EXPECT_EQ(cv::imread(path("unlabelled.png"), cv::IMREAD_COLOR).size(), cv::Size(180, 120)) << "no legend";

  vision::save_overlay(path("legend.png"), img, curves, 3);
  const cv::Mat out = cv::imread(path("legend.png"), cv::IMREAD_COLOR);
  ASSERT_EQ(out.cols, 180);
  ASSERT_GT(out.rows, 120 + 20) << "a legend strip below the image";
  const cv::Mat legend = out(cv::Rect(0, 120, out.cols, out.rows - 120));
  int green = 0, yellow = 0, dark = 0;
  for (int r = 0; r < legend.rows; ++r)
    for (int c = 0; c < legend.cols; ++c) {
      const cv::Vec3b p = legend.at<cv::Vec3b>(r, c);
      green += p[1] > 150 && p[0] < 80 && p[2] < 80;
      yellow += p[2] > 200 && p[1] > 180 && p[0] < 80;
      dark += sum(p) < 200;
    }
  EXPECT_GT(green, 10) << "line swatch";
  EXPECT_GT(yellow, 10) << "marker swatch";
  EXPECT_GT(dark, 40) << "label text";
  // A marker-only curve: a filled dot with a dark rim, and no line between the nodes.
  auto at = [&](double x, double y) {
    return out.at<cv::Vec3b>(static_cast<int>(3 * y + 1), static_cast<int>(3 * x + 1));
  };
  const cv::Vec3b centre = at(10, 18), between = at(14, 18);
  EXPECT_GT(centre[2], 200);
  EXPECT_GT(centre[1], 180);
  EXPECT_EQ(between, cv::Vec3b(128, 128, 128));
  EXPECT_LT(sum(out.at<cv::Vec3b>(3 * 18 + 1, 3 * 10 + 1 + 5)), 3 * 100) << "rim";
}

TEST_F(Pictures, ColourMapCarriesCurvesAndTheirLegend) {
  const Ramp field(20, 20, -1, 1);
  vision::ColourMapOptions options;
  vision::OverlayCurve ring;
  ring.points = {{4, 4}, {15, 4}, {15, 15}, {4, 15}};
  ring.colour = {0, 0, 0};
  ring.label = "wall";
  options.curves = {ring};
  vision::save_colour_map(path("with_curves.png"), field.values, field.mask, -1, 1, options);
  const cv::Mat out = cv::imread(path("with_curves.png"), cv::IMREAD_COLOR);
  const auto layout = vision::detail::colour_map_layout(20, 20, -1, 1, options);
  EXPECT_GT(out.rows, layout.canvas.height) << "legend below";
  EXPECT_LT(sum(out(layout.map).at<cv::Vec3b>(4 * 4 + 1, 4 * 10 + 1)), 400) << "curve drawn at the map's offset";
}

// A displacement arrow has a head: pixels beside the line just behind its tip are lit, and
// they are dark for the same curve without `arrow`; a zero-length arrow draws no head.
TEST_F(Pictures, ArrowsHaveAHeadAtTheirLastPoint) {
  const auto draw = [](bool arrow, const Eigen::Vector2d& to) {
    cv::Mat canvas(40, 40, CV_8UC3, cv::Scalar(0, 0, 0));
    vision::OverlayCurve c{{Eigen::Vector2d(5, 20), to}, false, {255, 255, 255}, 1, 0, ""};
    c.arrow = arrow;
    vision::detail::draw_curves(canvas, {c}, 1, "test");
    return canvas;
  };
  const auto beside_tip = [](const cv::Mat& m) {  // rows 16-18 and 22-24 at columns 30-33
    int lit = 0;
    for (int x = 30; x <= 33; ++x)
      for (int y : {16, 17, 18, 22, 23, 24}) lit += sum(m.at<cv::Vec3b>(y, x)) > 150;
    return lit;
  };
  EXPECT_GE(beside_tip(draw(true, {35, 20})), 4);
  EXPECT_EQ(beside_tip(draw(false, {35, 20})), 0);
  const cv::Mat dot = draw(true, {5, 20});
  EXPECT_EQ(cv::countNonZero(dot.reshape(1) > 150), cv::countNonZero(draw(false, {5, 20}).reshape(1) > 150));
}

}  // namespace
