#pragma once
// Image files through OpenCV: grayscale loading and saving, and contour overlays for results.
// The only efg header that includes OpenCV (link efg::vision).
//
// Images are Eigen::ArrayXXd with rows = y and cols = x; pixel (r, c) has its centre at x = c, y = r.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "efg/config.hpp"
#include "efg/error.hpp"
#include "efg/vision/metrics.hpp"

namespace efg::vision {

enum class BitDepth { u8, u16 };

struct Rgb {
  std::uint8_t r = 255, g = 0, b = 0;
};

/// One curve of an overlay: a polyline in pixel coordinates (x, y) and how to draw it.
struct OverlayCurve {
  Contour points;
  bool closed = true;
  Rgb colour{};
  int thickness = 1;      ///< line width in output pixels
  int marker_radius = 0;  ///< > 0 draws a dot of this radius (output pixels) at every point
};

namespace detail {

inline std::string describe_path(const std::string& path) { return "'" + path + "'"; }

// Gray image in [0, 1] -> 8-bit OpenCV matrix (rounded, clamped), non-finite values rejected.
inline cv::Mat to_cv_gray(const Eigen::ArrayXXd& img, BitDepth depth, const char* who, const std::string& path) {
  EFG_REQUIRE(img.size() > 0, who, ": image for ", describe_path(path), " is empty (", img.rows(), " x ", img.cols(),
              ")");
  EFG_REQUIRE(img.rows() <= INT32_MAX && img.cols() <= INT32_MAX, who, ": image ", img.rows(), " x ", img.cols(),
              " is too large for OpenCV");
  const bool wide = depth == BitDepth::u16;
  const double full = wide ? 65535.0 : 255.0;
  cv::Mat out(static_cast<int>(img.rows()), static_cast<int>(img.cols()), wide ? CV_16UC1 : CV_8UC1);
  for (Index r = 0; r < img.rows(); ++r)
    for (Index c = 0; c < img.cols(); ++c) {
      const double v = img(r, c);
      EFG_REQUIRE(std::isfinite(v), who, ": pixel (row ", r, ", col ", c, ") = ", v, " for ", describe_path(path),
                  " is not finite");
      const double level = std::round(std::clamp(v, 0.0, 1.0) * full);
      if (wide)
        out.at<std::uint16_t>(static_cast<int>(r), static_cast<int>(c)) = static_cast<std::uint16_t>(level);
      else
        out.at<std::uint8_t>(static_cast<int>(r), static_cast<int>(c)) = static_cast<std::uint8_t>(level);
    }
  return out;
}

inline void write_cv(const std::string& path, const cv::Mat& mat, const char* who) {
  bool written = false;
  try {
    written = cv::imwrite(path, mat);
  } catch (const cv::Exception& e) {
    ::efg::detail::throw_error(who, ": cannot write ", describe_path(path), ": ", e.what());
  }
  EFG_REQUIRE(written, who, ": cannot write ", describe_path(path),
              " (unknown extension, missing directory or no permission)");
}

}  // namespace detail

/// Reads a PNG, JPEG, PGM/PPM, TIFF (or any format OpenCV decodes) as gray in [0, 1]: colour is
/// converted to luminance, 8-bit values are divided by 255 and 16-bit by 65535; floating-point
/// files are taken as they are (must be finite). Throws efg::Error naming the path for a missing,
/// unreadable, empty or undecodable file.
inline Eigen::ArrayXXd load_image(const std::string& path) {
  std::error_code ec;
  EFG_REQUIRE(std::filesystem::exists(path, ec), "load_image: ", detail::describe_path(path), " does not exist");
  EFG_REQUIRE(!std::filesystem::is_directory(path, ec), "load_image: ", detail::describe_path(path),
              " is a directory, expected an image file");
  const auto bytes = std::filesystem::file_size(path, ec);
  EFG_REQUIRE(!ec, "load_image: cannot read ", detail::describe_path(path), ": ", ec.message());
  EFG_REQUIRE(bytes > 0, "load_image: ", detail::describe_path(path), " is empty (0 bytes)");
  cv::Mat mat;
  try {
    mat = cv::imread(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    ::efg::detail::throw_error("load_image: cannot decode ", detail::describe_path(path), ": ", e.what());
  }
  EFG_REQUIRE(!mat.empty(), "load_image: cannot decode ", detail::describe_path(path),
              " (unreadable, corrupt or not an image format OpenCV supports)");
  EFG_REQUIRE(mat.channels() == 1, "load_image: ", detail::describe_path(path), " decoded with ", mat.channels(),
              " channels, expected gray");
  double scale = 1.0;
  switch (mat.depth()) {
    case CV_8U: scale = 1.0 / 255.0; break;
    case CV_16U: scale = 1.0 / 65535.0; break;
    case CV_32F:
    case CV_64F: scale = 1.0; break;
    default:
      ::efg::detail::throw_error("load_image: ", detail::describe_path(path), " has OpenCV depth ", mat.depth(),
                          ", expected unsigned 8- or 16-bit or floating point");
  }
  cv::Mat as_double;
  mat.convertTo(as_double, CV_64F, scale);
  Eigen::ArrayXXd img(as_double.rows, as_double.cols);
  for (int r = 0; r < as_double.rows; ++r) {
    const double* row = as_double.ptr<double>(r);
    for (int c = 0; c < as_double.cols; ++c) img(r, c) = row[c];
  }
  EFG_REQUIRE(img.allFinite(), "load_image: ", detail::describe_path(path), " contains non-finite pixel values");
  return img;
}

/// Writes img as a gray image (format from the extension), values clamped to [0, 1] and rounded
/// to 8 or 16 bits (16-bit needs PNG, TIFF or PGM). Throws efg::Error naming the path on failure.
inline void save_image(const std::string& path, const Eigen::ArrayXXd& img, BitDepth depth = BitDepth::u8) {
  detail::write_cv(path, detail::to_cv_gray(img, depth, "save_image", path), "save_image");
}

/// Writes img (gray, clamped to [0, 1]) enlarged `scale` times with the curves drawn in colour
/// (anti-aliased, sub-pixel positions). Throws efg::Error naming the path on failure.
inline void save_overlay(const std::string& path, const Eigen::ArrayXXd& img, const std::vector<OverlayCurve>& curves,
                         int scale = 1) {
  EFG_REQUIRE(scale >= 1 && scale <= 16, "save_overlay: scale = ", scale, ", expected 1..16");
  cv::Mat gray = detail::to_cv_gray(img, BitDepth::u8, "save_overlay", path), colour;
  if (scale > 1) cv::resize(gray, gray, cv::Size(), scale, scale, cv::INTER_NEAREST);
  cv::cvtColor(gray, colour, cv::COLOR_GRAY2BGR);
  constexpr int kShift = 4;  // OpenCV fixed-point fraction bits for sub-pixel drawing
  constexpr double kOne = 1 << kShift;
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const OverlayCurve& curve = curves[k];
    EFG_REQUIRE(curve.thickness >= 1 && curve.marker_radius >= 0, "save_overlay: curve ", k, " has thickness ",
                curve.thickness, " and marker_radius ", curve.marker_radius, ", expected >= 1 and >= 0");
    std::vector<cv::Point> points;
    points.reserve(curve.points.size());
    for (std::size_t i = 0; i < curve.points.size(); ++i) {
      const Eigen::Vector2d& p = curve.points[i];
      EFG_REQUIRE(p.allFinite() && std::abs(p.x()) < 1e6 && std::abs(p.y()) < 1e6, "save_overlay: curve ", k,
                  " point ", i, " = (", p.x(), ", ", p.y(), ") is not finite or far outside the image");
      // Pixel centre c of the input is at scale * c + (scale - 1) / 2 in the output.
      const double x = scale * p.x() + (scale - 1) / 2.0, y = scale * p.y() + (scale - 1) / 2.0;
      points.emplace_back(static_cast<int>(std::lround(x * kOne)), static_cast<int>(std::lround(y * kOne)));
    }
    if (points.empty()) continue;
    const cv::Scalar bgr(curve.colour.b, curve.colour.g, curve.colour.r);
    cv::polylines(colour, std::vector<std::vector<cv::Point>>{points}, curve.closed, bgr, curve.thickness, cv::LINE_AA,
                  kShift);
    if (curve.marker_radius > 0)
      for (const cv::Point& p : points)
        cv::circle(colour, p, curve.marker_radius << kShift, bgr, cv::FILLED, cv::LINE_AA, kShift);
  }
  detail::write_cv(path, colour, "save_overlay");
}

/// Convenience overload: closed[k] says whether polylines[k] is closed (all closed if empty);
/// colours cycle through red, green, blue, yellow, magenta, cyan.
inline void save_overlay(const std::string& path, const Eigen::ArrayXXd& img, const std::vector<Contour>& polylines,
                         const std::vector<bool>& closed = {}, int scale = 1) {
  EFG_REQUIRE(closed.empty() || closed.size() == polylines.size(), "save_overlay: ", closed.size(),
              " closed flags for ", polylines.size(), " polylines, expected none or one each");
  static constexpr std::array<Rgb, 6> palette{
      {{255, 0, 0}, {0, 200, 0}, {0, 90, 255}, {255, 220, 0}, {255, 0, 255}, {0, 220, 220}}};
  std::vector<OverlayCurve> curves;
  for (std::size_t k = 0; k < polylines.size(); ++k)
    curves.push_back({polylines[k], closed.empty() ? true : static_cast<bool>(closed[k]), palette[k % palette.size()], 1, 0});
  save_overlay(path, img, curves, scale);
}

}  // namespace efg::vision
