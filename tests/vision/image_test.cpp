// Image files and overlays through OpenCV (efg/vision/image.hpp).
#include "efg/vision/image.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include "support/fpe_guard.hpp"

namespace {

namespace fs = std::filesystem;
using efg::Index;
using efg::vision::BitDepth;
using ::testing::HasSubstr;

// A fresh directory per test, removed afterwards.
class ImageFiles : public ::testing::Test {
protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("efg_vision_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

// Values exactly representable at the given depth: k / levels for a spread of k.
Eigen::ArrayXXd quantised_pattern(Index rows, Index cols, double levels) {
  Eigen::ArrayXXd img(rows, cols);
  for (Index c = 0; c < cols; ++c)
    for (Index r = 0; r < rows; ++r)
      img(r, c) = std::fmod(std::round(levels * (0.5 + 0.5 * std::sin(0.37 * r + 1.3 * c))) + 7 * r, levels + 1) / levels;
  return img;
}

TEST_F(ImageFiles, LosslessRoundTrips8And16Bit) {
  // Values k / 255 (8-bit) or k / 65535 (16-bit) survive save + load exactly (to the division's
  // rounding) in the lossless formats; rows stay y and cols stay x (non-square image).
  struct Case {
    const char* name;
    BitDepth depth;
    double levels;
  };
  for (const Case& c : {Case{"a8.png", BitDepth::u8, 255}, Case{"a16.png", BitDepth::u16, 65535},
                        Case{"a8.tif", BitDepth::u8, 255}, Case{"a16.tiff", BitDepth::u16, 65535},
                        Case{"a8.pgm", BitDepth::u8, 255}, Case{"a16.pgm", BitDepth::u16, 65535}}) {
    SCOPED_TRACE(c.name);
    const Eigen::ArrayXXd img = quantised_pattern(23, 41, c.levels);
    efg::vision::save_image(path(c.name), img, c.depth);
    const Eigen::ArrayXXd back = efg::vision::load_image(path(c.name));
    ASSERT_EQ(back.rows(), 23);
    ASSERT_EQ(back.cols(), 41);
    EXPECT_LT((back - img).abs().maxCoeff(), 1e-12);
  }
}

TEST_F(ImageFiles, SixteenBitFilesKeepTheirPrecision) {
  // A 16-bit file written by OpenCV directly (not by save_image) loads with 1/65535 steps, not
  // truncated to 8 bits: the values 1000 and 1001 must stay distinct.
  cv::Mat m(2, 3, CV_16UC1);
  m.setTo(1000);
  m.at<std::uint16_t>(1, 2) = 1001;
  m.at<std::uint16_t>(0, 0) = 65535;
  for (const char* name : {"b.png", "b.tif"}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(cv::imwrite(path(name), m));
    const Eigen::ArrayXXd img = efg::vision::load_image(path(name));
    EXPECT_DOUBLE_EQ(img(0, 1), 1000.0 / 65535.0);
    EXPECT_DOUBLE_EQ(img(1, 2), 1001.0 / 65535.0);
    EXPECT_DOUBLE_EQ(img(0, 0), 1.0);
  }
}

TEST_F(ImageFiles, ColourIsConvertedToGray) {
  // Pure red, green and blue 8-bit pixels load as their luminance 0.299, 0.587, 0.114 (OpenCV's
  // BT.601 weights), each within one 8-bit step; 16-bit colour likewise within 2 / 65535.
  cv::Mat bgr(1, 3, CV_8UC3);
  bgr.at<cv::Vec3b>(0, 0) = {0, 0, 255};
  bgr.at<cv::Vec3b>(0, 1) = {0, 255, 0};
  bgr.at<cv::Vec3b>(0, 2) = {255, 0, 0};
  ASSERT_TRUE(cv::imwrite(path("rgb.png"), bgr));
  const Eigen::ArrayXXd img = efg::vision::load_image(path("rgb.png"));
  ASSERT_EQ(img.cols(), 3);
  EXPECT_NEAR(img(0, 0), 0.299, 1.0 / 255);
  EXPECT_NEAR(img(0, 1), 0.587, 1.0 / 255);
  EXPECT_NEAR(img(0, 2), 0.114, 1.0 / 255);
  cv::Mat bgr16;
  bgr.convertTo(bgr16, CV_16UC3, 257.0);
  ASSERT_TRUE(cv::imwrite(path("rgb16.png"), bgr16));
  const Eigen::ArrayXXd img16 = efg::vision::load_image(path("rgb16.png"));
  EXPECT_NEAR(img16(0, 0), 0.299, 2.0 / 65535 + 1e-3);  // + conversion-weight rounding
  EXPECT_NEAR(img16(0, 1), 0.587, 2.0 / 65535 + 1e-3);
}

TEST_F(ImageFiles, JpegIsLossyButClose) {
  // JPEG at OpenCV's default quality on a smooth image: mean error below 1% of full scale.
  Eigen::ArrayXXd img(32, 48);
  for (Index c = 0; c < 48; ++c)
    for (Index r = 0; r < 32; ++r) img(r, c) = 0.5 + 0.4 * std::sin(0.1 * c) * std::cos(0.15 * r);
  efg::vision::save_image(path("smooth.jpg"), img);
  const Eigen::ArrayXXd back = efg::vision::load_image(path("smooth.jpg"));
  EXPECT_LT((back - img).abs().mean(), 0.01);
}

TEST_F(ImageFiles, SaveClampsToUnitRange) {
  // Out-of-range values are clamped, not wrapped: -0.5 -> 0, 1.7 -> 1; 0.5 -> round(127.5) = 128.
  Eigen::ArrayXXd img(1, 3);
  img << -0.5, 1.7, 0.5;
  efg::vision::save_image(path("clamp.png"), img);
  const Eigen::ArrayXXd back = efg::vision::load_image(path("clamp.png"));
  EXPECT_EQ(back(0, 0), 0.0);
  EXPECT_EQ(back(0, 1), 1.0);
  EXPECT_DOUBLE_EQ(back(0, 2), 128.0 / 255.0);
}

TEST_F(ImageFiles, UnreadableFilesAreErrorsNamingThePath) {
  // Missing, empty, garbage and directory paths each give an efg::Error that names the path.
  const std::string missing = path("missing.png");
  EXPECT_THAT([&] { efg::vision::load_image(missing); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("'" + missing + "' does not exist")));
  const std::string empty = path("empty.png");
  std::ofstream(empty).close();
  EXPECT_THAT([&] { efg::vision::load_image(empty); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("'" + empty + "' is empty (0 bytes)")));
  const std::string garbage = path("garbage.png");
  std::ofstream(garbage) << "this is not a PNG file\n";
  EXPECT_THAT([&] { efg::vision::load_image(garbage); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("cannot decode '" + garbage + "'")));
  const std::string truncated = path("truncated.png");
  efg::vision::save_image(path("whole.png"), quantised_pattern(16, 16, 255));
  {
    std::ifstream in(path("whole.png"), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(truncated, std::ios::binary) << bytes.substr(0, 20);
  }
  EXPECT_THAT([&] { efg::vision::load_image(truncated); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("'" + truncated + "'")));
  EXPECT_THAT([&] { efg::vision::load_image(dir_.string()); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("is a directory")));
}

// The pixel limit is checked on the size the header declares, before decoding: a 389 KB PNG
// declaring 20000 x 20000 used to take 6.7 GB and a minute. Each header reader is checked on a
// file OpenCV wrote (12 x 7 = 84 pixels: refused at 83, read at 84); a format without a reader
// here (Sun raster) is checked after decoding.
TEST_F(ImageFiles, PixelLimitIsCheckedBeforeDecoding) {
  const Eigen::ArrayXXd img = quantised_pattern(7, 12, 255);
  efg::vision::ImageLoadOptions just_below;
  just_below.max_pixels = 83;
  efg::vision::ImageLoadOptions exact;
  exact.max_pixels = 84;
  for (const char* name : {"a.png", "a.jpg", "a.pgm", "a.bmp", "a.tif", "a.sr"}) {
    SCOPED_TRACE(name);
    efg::vision::save_image(path(name), img);
    EXPECT_THAT([&] { efg::vision::load_image(path(name), just_below); },
                testing::ThrowsMessage<efg::Error>(
                    HasSubstr("declares 12 x 7 = 84 pixels, beyond ImageLoadOptions::max_pixels = 83")));
    EXPECT_EQ(efg::vision::load_image(path(name), exact).size(), 84);
    const auto declared = efg::vision::detail::declared_image_size(path(name));
    EXPECT_EQ(declared.known, std::string(name) != "a.sr");
    if (declared.known) {
      EXPECT_EQ(declared.width, 12);
      EXPECT_EQ(declared.height, 7);
    }
  }
  // Netpbm with a comment before the size, as other writers make it.
  std::ofstream(path("comment.pgm"), std::ios::binary) << "P5\n# made by hand\n12 7\n255\n" << std::string(84, 'x');
  EXPECT_THAT([&] { efg::vision::load_image(path("comment.pgm"), just_below); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("declares 12 x 7 = 84 pixels")));
  EXPECT_EQ(efg::vision::load_image(path("comment.pgm"), exact).size(), 84);
  // A PNG whose header is edited to declare 20000 x 20000 (its checksum no longer matches, which
  // shows the limit is met before the decoder reads the header).
  efg::vision::save_image(path("huge.png"), img);
  std::string bytes;
  {
    std::ifstream in(path("huge.png"), std::ios::binary);
    bytes.assign((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  const char side[4] = {0, 0, 0x4E, 0x20};  // 20000, big-endian
  bytes.replace(16, 4, side, 4);
  bytes.replace(20, 4, side, 4);
  std::ofstream(path("huge.png"), std::ios::binary) << bytes;
  EXPECT_THAT([&] { efg::vision::load_image(path("huge.png")); },
              testing::ThrowsMessage<efg::Error>(HasSubstr(
                  "declares 20000 x 20000 = 400000000 pixels, beyond ImageLoadOptions::max_pixels = 67108864")));
  efg::vision::ImageLoadOptions none;
  none.max_pixels = 0;
  EXPECT_THAT([&] { efg::vision::load_image(path("a.png"), none); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("max_pixels = 0, expected >= 1")));
}

TEST_F(ImageFiles, UnwritableFilesAreErrorsNamingThePath) {
  efg::test::FpeTrapsOff guard;
  const Eigen::ArrayXXd img = Eigen::ArrayXXd::Constant(4, 4, 0.5);
  const std::string no_dir = path("no/such/dir/out.png");
  EXPECT_THAT([&] { efg::vision::save_image(no_dir, img); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("cannot write '" + no_dir + "'")));
  const std::string bad_ext = path("out.not_an_image_format");
  EXPECT_THAT([&] { efg::vision::save_image(bad_ext, img); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("cannot write '" + bad_ext + "'")));
  EXPECT_THAT([&] { efg::vision::save_image(path("e.png"), Eigen::ArrayXXd()); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("is empty (0 x 0)")));
  Eigen::ArrayXXd with_nan = img;
  with_nan(2, 1) = std::nan("");
  EXPECT_THAT([&] { efg::vision::save_image(path("n.png"), with_nan); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("pixel (row 2, col 1) = nan")));
  EXPECT_FALSE(fs::exists(path("n.png")));
}

TEST_F(ImageFiles, OverlayDrawsCurvesInColour) {
  // A red closed square and a green open polyline over a mid-gray image, enlarged 3 times:
  // pixels on the red square's edge are red-dominated, the open polyline's missing closing
  // segment is not drawn, and pixels away from both keep the gray level 128.
  const Eigen::ArrayXXd img = Eigen::ArrayXXd::Constant(30, 40, 0.5);
  efg::vision::OverlayCurve square;
  square.points = {{5, 5}, {25, 5}, {25, 20}, {5, 20}};
  square.colour = {255, 0, 0};
  efg::vision::OverlayCurve open;
  open.points = {{30, 2}, {38, 2}, {38, 27}};
  open.closed = false;
  open.colour = {0, 255, 0};
  efg::vision::save_overlay(path("overlay.png"), img, {square, open}, 3);
  const cv::Mat out = cv::imread(path("overlay.png"), cv::IMREAD_COLOR);
  ASSERT_EQ(out.rows, 90);
  ASSERT_EQ(out.cols, 120);
  auto at = [&](double x, double y) {  // input pixel coordinates -> output pixel (B, G, R)
    return out.at<cv::Vec3b>(static_cast<int>(std::lround(3 * y + 1)), static_cast<int>(std::lround(3 * x + 1)));
  };
  const cv::Vec3b on_red = at(15, 5), on_green = at(38, 15), off = at(15, 12), closing = at(34, 14.5);
  EXPECT_GT(on_red[2], on_red[1] + 60);
  EXPECT_GT(on_green[1], on_green[2] + 60);
  EXPECT_EQ(off, cv::Vec3b(128, 128, 128));
  EXPECT_EQ(closing, cv::Vec3b(128, 128, 128));  // the segment (38, 27) -> (30, 2) is absent

  // Convenience overload with default colours writes a file of the input size.
  efg::vision::save_overlay(path("simple.png"), img, std::vector<efg::vision::Contour>{square.points});
  EXPECT_EQ(cv::imread(path("simple.png"), cv::IMREAD_COLOR).cols, 40);
}

TEST_F(ImageFiles, OverlayBadInputIsRejected) {
  efg::test::FpeTrapsOff guard;
  const Eigen::ArrayXXd img = Eigen::ArrayXXd::Constant(10, 10, 0.5);
  efg::vision::OverlayCurve curve;
  curve.points = {{1, 1}, {std::nan(""), 2}};
  EXPECT_THAT([&] { efg::vision::save_overlay(path("o.png"), img, {curve}); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("curve 0 point 1 = (nan, 2)")));
  EXPECT_THAT([&] { efg::vision::save_overlay(path("o.png"), img, std::vector<efg::vision::OverlayCurve>{}, 0); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("scale = 0")));
  curve.points = {{1, 1}, {2, 2}};
  curve.thickness = 0;
  EXPECT_THAT([&] { efg::vision::save_overlay(path("o.png"), img, {curve}); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("thickness 0")));
  EXPECT_THAT(
      [&] {
        efg::vision::save_overlay(path("o.png"), img, std::vector<efg::vision::Contour>{{{1, 1}, {2, 2}}},
                                  std::vector<bool>{true, false});
      },
      testing::ThrowsMessage<efg::Error>(HasSubstr("2 closed flags for 1 polylines")));
  const std::string no_dir = path("missing_dir/o.png");
  EXPECT_THAT([&] { efg::vision::save_overlay(no_dir, img, std::vector<efg::vision::OverlayCurve>{}); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("cannot write '" + no_dir + "'")));
}

// The colour map: masked pixels black, the ramp's ends at the range's colours, a colour bar on
// the right; bad ranges and sizes named.
TEST_F(ImageFiles, ColourMapWithBarAndBadInput) {
  efg::test::FpeTrapsOff guard;
  Eigen::ArrayXXd values(4, 6);
  for (Index r = 0; r < 4; ++r)
    for (Index c = 0; c < 6; ++c) values(r, c) = c / 5.0;
  efg::vision::Mask mask = efg::vision::Mask::Constant(4, 6, true);
  mask(0, 0) = false;
  efg::vision::ColourMapOptions options;
  options.scale = 2;
  efg::vision::save_colour_map(path("map.png"), values, mask, 0.0, 1.0, options);
  const cv::Mat out = cv::imread(path("map.png"), cv::IMREAD_COLOR);
  const auto layout = efg::vision::detail::colour_map_layout(4, 6, 0.0, 1.0, options);
  ASSERT_EQ(out.rows, layout.canvas.height);
  ASSERT_EQ(out.cols, layout.canvas.width);
  EXPECT_EQ(layout.map.size(), cv::Size(12, 8));
  EXPECT_GT(layout.bar.x, layout.map.x + 12) << "colour bar right of the map";
  const cv::Mat map = out(layout.map);
  EXPECT_EQ(map.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0)) << "masked pixel";
  cv::Mat level(1, 2, CV_8UC1), ramp;
  level.at<std::uint8_t>(0, 0) = 0;
  level.at<std::uint8_t>(0, 1) = 255;
  cv::applyColorMap(level, ramp, cv::COLORMAP_VIRIDIS);
  EXPECT_EQ(map.at<cv::Vec3b>(2, 0), ramp.at<cv::Vec3b>(0, 0)) << "lo end";
  EXPECT_EQ(map.at<cv::Vec3b>(2, 11), ramp.at<cv::Vec3b>(0, 1)) << "hi end";
  EXPECT_THAT([&] { efg::vision::save_colour_map(path("m.png"), values, mask, 1.0, 1.0); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("range [1, 1]")));
  EXPECT_THAT([&] { efg::vision::save_colour_map(path("m.png"), values, efg::vision::Mask(3, 6), 0.0, 1.0); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("mask 3 x 6")));
  options.scale = 0;
  EXPECT_THAT([&] { efg::vision::save_colour_map(path("m.png"), values, mask, 0.0, 1.0, options); },
              testing::ThrowsMessage<efg::Error>(HasSubstr("scale = 0")));
}
}  // namespace
