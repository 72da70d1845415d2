#pragma once
/// @file
/// Image files through OpenCV: grayscale loading and saving, and contour overlays for results.
/// The only efg header that includes OpenCV (link efg::vision).
///
/// Images are Eigen::ArrayXXd with rows = y and cols = x; pixel (r, c) has its centre at x = c, y = r.

#include <algorithm>
#include <array>
#include <cmath>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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

/// Bits per sample of a written gray image.
enum class BitDepth { u8, u16 };

/// An 8-bit colour (red by default).
struct Rgb {
  std::uint8_t r = 255, g = 0, b = 0;  ///< components, 0..255
};

/// One curve of an overlay: a polyline in pixel coordinates (x, y) and how to draw it.
struct OverlayCurve {
  Contour points;         ///< pixel coordinates of the input image (x = column, y = row)
  bool closed = true;     ///< draw the closing segment
  Rgb colour{};           ///< line and marker colour
  int thickness = 1;      ///< line width in output pixels
  int marker_radius = 0;  ///< > 0 draws a dot of this radius (output pixels) at every point
};

/// Limits of load_image.
struct ImageLoadOptions {
  /// Files declaring more pixels are refused before decoding (8192^2 = 2^26 by default, 512 MB as
  /// doubles): a small compressed file can declare gigapixels.
  double max_pixels = 67108864;
};

namespace detail {

inline std::string describe_path(const std::string& path) { return "'" + path + "'"; }

/// Width and height declared by an image file's header, read without decoding.
struct DeclaredSize {
  bool known = false;
  double width = 0, height = 0;
};

inline std::uint32_t big_endian(const unsigned char* p, int bytes) {
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
  return v;
}

inline std::uint32_t little_endian(const unsigned char* p, int bytes) {
  std::uint32_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

/// The size a PNG, JPEG, PNM/PAM/PFM, BMP or TIFF header declares; unknown for other formats
/// (and for headers this reader does not follow, e.g. BigTIFF), which OpenCV then sizes.
inline DeclaredSize declared_image_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<unsigned char> head(512);
  in.read(reinterpret_cast<char*>(head.data()), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const std::size_t n = head.size();
  const unsigned char* h = head.data();
  auto sized = [](double w, double hgt) { return DeclaredSize{true, w, hgt}; };
  if (n >= 24 && big_endian(h, 4) == 0x89504E47u && std::equal(h + 12, h + 16, "IHDR"))
    return sized(big_endian(h + 16, 4), big_endian(h + 20, 4));
  if (n >= 26 && h[0] == 'B' && h[1] == 'M') {
    const auto height = static_cast<std::int32_t>(little_endian(h + 22, 4));  // negative: top-down rows
    return sized(little_endian(h + 18, 4), std::abs(static_cast<double>(height)));
  }
  if (n >= 8 && (big_endian(h, 4) == 0x49492A00u || big_endian(h, 4) == 0x4D4D002Au)) {
    const bool little = h[0] == 'I';
    auto read = [&](std::uint64_t at, int bytes, std::uint32_t& v) {
      unsigned char b[4];
      in.clear();
      in.seekg(static_cast<std::streamoff>(at));
      if (!in.read(reinterpret_cast<char*>(b), bytes)) return false;
      v = little ? little_endian(b, bytes) : big_endian(b, bytes);
      return true;
    };
    std::uint32_t ifd = 0, entries = 0, width = 0, height = 0;
    if (!read(4, 4, ifd) || !read(ifd, 2, entries)) return {};
    for (std::uint32_t e = 0; e < entries && e < 4096; ++e) {
      std::uint32_t tag = 0, type = 0, value = 0;
      const std::uint64_t at = std::uint64_t{ifd} + 2 + 12 * std::uint64_t{e};
      if (!read(at, 2, tag) || !read(at + 2, 2, type) || !read(at + 8, type == 3 ? 2 : 4, value)) return {};
      if (tag == 256) width = value;
      if (tag == 257) height = value;
    }
    return width > 0 && height > 0 ? sized(width, height) : DeclaredSize{};
  }
  if (n >= 4 && h[0] == 0xFF && h[1] == 0xD8) {
    // Segments until a start-of-frame marker (C0..CF except DHT C4, JPG C8, DAC CC).
    std::uint64_t at = 2;
    for (int segments = 0; segments < 4096; ++segments) {
      unsigned char b[9];
      in.clear();
      in.seekg(static_cast<std::streamoff>(at));
      if (!in.read(reinterpret_cast<char*>(b), 4) || b[0] != 0xFF) return {};
      const unsigned marker = b[1];
      if (marker == 0xFF) {  // fill byte
        ++at;
        continue;
      }
      if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) {  // no length field
        at += 2;
        continue;
      }
      if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC) {
        if (!in.read(reinterpret_cast<char*>(b + 4), 5)) return {};
        return sized(big_endian(b + 7, 2), big_endian(b + 5, 2));
      }
      at += 2 + big_endian(b + 2, 2);
    }
    return {};
  }
  if (n >= 3 && h[0] == 'P' && ((h[1] >= '1' && h[1] <= '7') || h[1] == 'f' || h[1] == 'F')) {
    // Netpbm: two decimal numbers after the magic, with # comments (P7: WIDTH and HEIGHT lines).
    std::string text(reinterpret_cast<const char*>(h) + 2, n - 2);
    if (h[1] == '7') {
      const auto w = text.find("WIDTH"), hh = text.find("HEIGHT");
      if (w == std::string::npos || hh == std::string::npos) return {};
      return sized(std::strtod(text.c_str() + w + 5, nullptr), std::strtod(text.c_str() + hh + 6, nullptr));
    }
    double numbers[2];
    std::size_t i = 0;
    for (int k = 0; k < 2; ++k) {
      while (i < text.size() && (std::isspace(static_cast<unsigned char>(text[i])) || text[i] == '#')) {
        if (text[i] == '#') i = text.find('\n', i);
        if (i == std::string::npos) return {};
        ++i;
      }
      char* end = nullptr;
      numbers[k] = std::strtod(text.c_str() + i, &end);
      if (end == text.c_str() + i) return {};
      i = static_cast<std::size_t>(end - text.c_str());
    }
    return sized(numbers[0], numbers[1]);
  }
  return {};
}

inline void check_pixel_count(double width, double height, const ImageLoadOptions& options, const std::string& path) {
  EFG_REQUIRE(width * height <= options.max_pixels, "load_image: ", describe_path(path), " declares ", width, " x ",
              height, " = ", width * height, " pixels, beyond ImageLoadOptions::max_pixels = ", options.max_pixels);
}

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
/// unreadable, empty or undecodable file, and for one larger than options.max_pixels (read from
/// the header before decoding for PNG, JPEG, Netpbm, BMP and TIFF; after decoding otherwise).
/// @param path the image file.
/// @param options the pixel limit.
/// @return rows x columns gray values in [0, 1] (floating-point files: as stored).
inline Eigen::ArrayXXd load_image(const std::string& path, const ImageLoadOptions& options = {}) {
  EFG_REQUIRE(options.max_pixels >= 1, "load_image: max_pixels = ", options.max_pixels, ", expected >= 1");
  std::error_code ec;
  EFG_REQUIRE(std::filesystem::exists(path, ec), "load_image: ", detail::describe_path(path), " does not exist");
  EFG_REQUIRE(!std::filesystem::is_directory(path, ec), "load_image: ", detail::describe_path(path),
              " is a directory, expected an image file");
  const auto bytes = std::filesystem::file_size(path, ec);
  EFG_REQUIRE(!ec, "load_image: cannot read ", detail::describe_path(path), ": ", ec.message());
  EFG_REQUIRE(bytes > 0, "load_image: ", detail::describe_path(path), " is empty (0 bytes)");
  const detail::DeclaredSize declared = detail::declared_image_size(path);
  if (declared.known) detail::check_pixel_count(declared.width, declared.height, options, path);
  cv::Mat mat;
  try {
    mat = cv::imread(path, cv::IMREAD_GRAYSCALE | cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    ::efg::detail::throw_error("load_image: cannot decode ", detail::describe_path(path), ": ", e.what());
  }
  EFG_REQUIRE(!mat.empty(), "load_image: cannot decode ", detail::describe_path(path),
              " (unreadable, corrupt or not an image format OpenCV supports)");
  detail::check_pixel_count(mat.cols, mat.rows, options, path);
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
  try {
    mat.convertTo(as_double, CV_64F, scale);
  } catch (const cv::Exception& e) {
    ::efg::detail::throw_error("load_image: cannot convert ", detail::describe_path(path), " to double: ", e.what());
  }
  Eigen::ArrayXXd img(as_double.rows, as_double.cols);
  for (int r = 0; r < as_double.rows; ++r) {
    const double* row = as_double.ptr<double>(r);
    for (int c = 0; c < as_double.cols; ++c) img(r, c) = row[c];
  }
  EFG_REQUIRE(img.allFinite(), "load_image: ", detail::describe_path(path), " contains non-finite pixel values");
  return img;
}

namespace detail {

// Draws the curves on a BGR image enlarged `scale` times from pixel coordinates: the pixel
// centre c of the input is at scale * c + (scale - 1) / 2 in the output.
inline void draw_curves(cv::Mat& colour, const std::vector<OverlayCurve>& curves, int scale, const char* who) {
  constexpr int kShift = 4;  // OpenCV fixed-point fraction bits for sub-pixel drawing
  constexpr double kOne = 1 << kShift;
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const OverlayCurve& curve = curves[k];
    EFG_REQUIRE(curve.thickness >= 1 && curve.marker_radius >= 0, who, ": curve ", k, " has thickness ",
                curve.thickness, " and marker_radius ", curve.marker_radius, ", expected >= 1 and >= 0");
    std::vector<cv::Point> points;
    points.reserve(curve.points.size());
    for (std::size_t i = 0; i < curve.points.size(); ++i) {
      const Eigen::Vector2d& p = curve.points[i];
      EFG_REQUIRE(p.allFinite() && std::abs(p.x()) < 1e6 && std::abs(p.y()) < 1e6, who, ": curve ", k,
                  " point ", i, " = (", p.x(), ", ", p.y(), ") is not finite or far outside the image");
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
}

}  // namespace detail

/// Writes img as a gray image (format from the extension), values clamped to [0, 1] and rounded
/// to 8 or 16 bits (16-bit needs PNG, TIFF or PGM). Throws efg::Error naming the path on failure.
/// @param path output file; its extension picks the format.
/// @param img gray values, rows x columns, not empty.
/// @param depth u8 or u16.
inline void save_image(const std::string& path, const Eigen::ArrayXXd& img, BitDepth depth = BitDepth::u8) {
  detail::write_cv(path, detail::to_cv_gray(img, depth, "save_image", path), "save_image");
}

/// Writes img (gray, clamped to [0, 1]) enlarged `scale` times with the curves drawn in colour
/// (anti-aliased, sub-pixel positions). Throws efg::Error naming the path on failure.
/// @param path output file (PNG, say).
/// @param img gray background.
/// @param curves drawn in order, later ones on top.
/// @param scale 1..16 output pixels per image pixel.
inline void save_overlay(const std::string& path, const Eigen::ArrayXXd& img, const std::vector<OverlayCurve>& curves,
                         int scale = 1) {
  EFG_REQUIRE(scale >= 1 && scale <= 16, "save_overlay: scale = ", scale, ", expected 1..16");
  cv::Mat gray = detail::to_cv_gray(img, BitDepth::u8, "save_overlay", path), colour;
  if (scale > 1) cv::resize(gray, gray, cv::Size(), scale, scale, cv::INTER_NEAREST);
  cv::cvtColor(gray, colour, cv::COLOR_GRAY2BGR);
  detail::draw_curves(colour, curves, scale, "save_overlay");
  detail::write_cv(path, colour, "save_overlay");
}

/// Writes `values` as a colour map (OpenCV's viridis, `lo` dark to `hi` bright, clamped) where
/// `mask` is set and black elsewhere, enlarged `scale` times, with a colour bar on the right
/// labelled lo and hi, and the curves drawn on top as in save_overlay. One fixed scale across
/// several maps is what makes them comparable (the seed's Fig. 6).
/// @param path output file.
/// @param values the field per pixel, the size of `mask`.
/// @param mask where to colour.
/// @param lo, hi the colour bar's ends, lo < hi; values outside are clamped.
/// @param curves drawn on top, as in save_overlay.
/// @param scale 1..16 output pixels per image pixel.
inline void save_colour_map(const std::string& path, const Eigen::ArrayXXd& values, const Mask& mask, double lo,
                            double hi, const std::vector<OverlayCurve>& curves = {}, int scale = 4) {
  EFG_REQUIRE(values.rows() == mask.rows() && values.cols() == mask.cols() && values.size() > 0, "save_colour_map: values ",
              values.rows(), " x ", values.cols(), " and mask ", mask.rows(), " x ", mask.cols(),
              ", expected one non-empty size");
  EFG_REQUIRE(std::isfinite(lo) && std::isfinite(hi) && lo < hi, "save_colour_map: range [", lo, ", ", hi,
              "], expected finite lo < hi");
  EFG_REQUIRE(scale >= 1 && scale <= 16, "save_colour_map: scale = ", scale, ", expected 1..16");
  const int rows = static_cast<int>(values.rows()), cols = static_cast<int>(values.cols());
  cv::Mat level(rows, cols, CV_8UC1);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double v = values(r, c);
      const double t = std::isfinite(v) ? std::clamp((v - lo) / (hi - lo), 0.0, 1.0) : 0.0;
      level.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(std::lround(255 * t));
    }
  cv::Mat map;
  cv::applyColorMap(level, map, cv::COLORMAP_VIRIDIS);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (!mask(r, c) || !std::isfinite(values(r, c))) map.at<cv::Vec3b>(r, c) = cv::Vec3b(0, 0, 0);
  if (scale > 1) cv::resize(map, map, cv::Size(), scale, scale, cv::INTER_NEAREST);
  detail::draw_curves(map, curves, scale, "save_colour_map");
  // Colour bar: a vertical ramp, hi at the top, with its two limits written beside it.
  const int bar_width = 16, margin = 8, label_width = 72, height = map.rows;
  cv::Mat out(height, map.cols + margin + bar_width + label_width, CV_8UC3, cv::Scalar(255, 255, 255));
  map.copyTo(out(cv::Rect(0, 0, map.cols, map.rows)));
  cv::Mat ramp(height, 1, CV_8UC1);
  for (int r = 0; r < height; ++r)
    ramp.at<std::uint8_t>(r, 0) = static_cast<std::uint8_t>(std::lround(255.0 * (height - 1 - r) / std::max(1, height - 1)));
  cv::Mat ramp_colour;
  cv::applyColorMap(ramp, ramp_colour, cv::COLORMAP_VIRIDIS);
  cv::resize(ramp_colour, ramp_colour, cv::Size(bar_width, height), 0, 0, cv::INTER_NEAREST);
  ramp_colour.copyTo(out(cv::Rect(map.cols + margin, 0, bar_width, height)));
  auto label = [&](double v, int y) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", v);
    cv::putText(out, text, cv::Point(map.cols + margin + bar_width + 4, y), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  };
  label(hi, 14);
  label(lo, height - 4);
  detail::write_cv(path, out, "save_colour_map");
}

/// Convenience overload: closed[k] says whether polylines[k] is closed (all closed if empty);
/// colours cycle through red, green, blue, yellow, magenta, cyan.
/// @param path output file.
/// @param img gray background.
/// @param polylines pixel coordinates.
/// @param closed none, or one flag per polyline.
/// @param scale 1..16.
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
