#pragma once
/// @file
/// Image files through OpenCV: grayscale loading and saving, contour overlays with legends, and
/// colour maps of fields with a colour bar, units and axes.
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
#include <optional>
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
  int thickness = 1;      ///< line width in output pixels; 0 draws the markers only (particles, nodes)
  int marker_radius = 0;  ///< > 0 draws a filled dot of this radius (output pixels) at every point
  /// Shown in a legend below the picture; curves sharing a label get one entry (e.g. one per node).
  std::string label{};
  bool arrow = false;  ///< an arrow head at the last point (open curves with a line: displacements)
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

inline cv::Scalar to_bgr(const Rgb& c) { return cv::Scalar(c.b, c.g, c.r); }

// A curve's dots: filled, with a dark rim from radius 2 up so that they stand out on any
// background and differ from a line of the same colour.
inline void draw_marker(cv::Mat& out, cv::Point centre, int radius, const Rgb& colour, int shift) {
  if (radius >= 2) cv::circle(out, centre, (radius + 1) << shift, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA, shift);
  cv::circle(out, centre, radius << shift, to_bgr(colour), cv::FILLED, cv::LINE_AA, shift);
}

// Draws the curves on a BGR image enlarged `scale` times from pixel coordinates, the input's
// pixel (0, 0) at `offset`: the pixel centre c of the input is at scale * c + (scale - 1) / 2.
// Two barbs at the end b of the segment a -> b (fixed-point coordinates with `shift` fraction
// bits), a third of its length, between 3 and 8 output pixels, 25 degrees off the line.
inline void draw_arrow_head(cv::Mat& colour, cv::Point a, cv::Point b, const OverlayCurve& curve, int shift) {
  const double one = 1 << shift, dx = b.x - a.x, dy = b.y - a.y, length = std::hypot(dx, dy);
  if (length < one) return;  // shorter than a pixel: no direction to show
  const double head = std::clamp(length / 3, 3 * one, 8 * one), ux = -dx / length, uy = -dy / length;
  for (double angle : {0.436, -0.436}) {
    const double c = std::cos(angle), s = std::sin(angle);
    const cv::Point barb(b.x + static_cast<int>(std::lround(head * (c * ux - s * uy))),
                         b.y + static_cast<int>(std::lround(head * (s * ux + c * uy))));
    cv::line(colour, b, barb, to_bgr(curve.colour), curve.thickness, cv::LINE_AA, shift);
  }
}

inline void draw_curves(cv::Mat& colour, const std::vector<OverlayCurve>& curves, int scale, const char* who,
                        cv::Point offset = {0, 0}) {
  constexpr int kShift = 4;  // OpenCV fixed-point fraction bits for sub-pixel drawing
  constexpr double kOne = 1 << kShift;
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const OverlayCurve& curve = curves[k];
    EFG_REQUIRE(curve.thickness >= 0 && curve.marker_radius >= 0 && curve.thickness + curve.marker_radius > 0, who,
                ": curve ", k, " has thickness ", curve.thickness, " and marker_radius ", curve.marker_radius,
                ", expected >= 0 each and a line or markers (not both 0)");
    std::vector<cv::Point> points;
    points.reserve(curve.points.size());
    for (std::size_t i = 0; i < curve.points.size(); ++i) {
      const Eigen::Vector2d& p = curve.points[i];
      EFG_REQUIRE(p.allFinite() && std::abs(p.x()) < 1e6 && std::abs(p.y()) < 1e6, who, ": curve ", k,
                  " point ", i, " = (", p.x(), ", ", p.y(), ") is not finite or far outside the image");
      const double x = scale * p.x() + (scale - 1) / 2.0 + offset.x, y = scale * p.y() + (scale - 1) / 2.0 + offset.y;
      points.emplace_back(static_cast<int>(std::lround(x * kOne)), static_cast<int>(std::lround(y * kOne)));
    }
    if (points.empty()) continue;
    if (curve.thickness > 0)
      cv::polylines(colour, std::vector<std::vector<cv::Point>>{points}, curve.closed, to_bgr(curve.colour),
                    curve.thickness, cv::LINE_AA, kShift);
    if (curve.arrow && curve.thickness > 0 && points.size() >= 2)
      draw_arrow_head(colour, points[points.size() - 2], points.back(), curve, kShift);
    if (curve.marker_radius > 0)
      for (const cv::Point& p : points) draw_marker(colour, p, curve.marker_radius, curve.colour, kShift);
  }
}

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.45;
const cv::Scalar kInk(0, 0, 0);

inline cv::Size text_size(const std::string& text) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, kFontScale, 1, &baseline);
}

inline void put_text(cv::Mat& out, const std::string& text, cv::Point baseline_left) {
  cv::putText(out, text, baseline_left, kFont, kFontScale, kInk, 1, cv::LINE_AA);
}

inline std::string format_number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", v);
  return text;
}

// About `target` round values (1, 2 or 5 times a power of ten apart) within [lo, hi].
inline std::vector<double> round_ticks(double lo, double hi, int target) {
  const double raw = (hi - lo) / std::max(1, target - 1);
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  double step = 10 * decade;
  for (double m : {1.0, 2.0, 5.0})
    if (m * decade >= raw) {
      step = m * decade;
      break;
    }
  std::vector<double> ticks;
  for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + 1e-9 * step; t += step)
    ticks.push_back(std::abs(t) < 1e-9 * step ? 0.0 : t);  // an exact 0, not -1e-17
  return ticks;
}

// The entries of the legend: the first curve of each distinct non-empty label, in order.
inline std::vector<const OverlayCurve*> legend_entries(const std::vector<OverlayCurve>& curves) {
  std::vector<const OverlayCurve*> entries;
  for (const OverlayCurve& c : curves)
    if (!c.label.empty() && std::none_of(entries.begin(), entries.end(),
                                         [&](const OverlayCurve* e) { return e->label == c.label; }))
      entries.push_back(&c);
  return entries;
}

// The legend as a white strip of at least `width` columns (none when no curve has a label):
// a swatch (a line, a dot or both, as the curve is drawn) and the label per entry, wrapped
// into rows, inside a grey frame.
inline cv::Mat render_legend(const std::vector<OverlayCurve>& curves, int width) {
  const std::vector<const OverlayCurve*> entries = legend_entries(curves);
  if (entries.empty()) return {};
  constexpr int pad = 6, swatch = 26, gap = 6, spacing = 14, row_height = 20;
  std::vector<int> entry_width;
  int widest = 0;
  for (const OverlayCurve* e : entries) {
    entry_width.push_back(swatch + gap + text_size(e->label).width);
    widest = std::max(widest, entry_width.back());
  }
  width = std::max(width, widest + 4 * pad);
  // Rows: entries placed left to right, a new row when the next does not fit.
  std::vector<cv::Point> origin;
  int x = 2 * pad, y = 2 * pad;
  for (int w : entry_width) {
    if (x > 2 * pad && x + w > width - 2 * pad) {
      x = 2 * pad;
      y += row_height;
    }
    origin.emplace_back(x, y);
    x += w + spacing;
  }
  cv::Mat out(y + row_height + 2 * pad, width, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::rectangle(out, cv::Rect(pad, pad, width - 2 * pad, out.rows - 2 * pad), cv::Scalar(150, 150, 150), 1);
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const OverlayCurve& e = *entries[k];
    const int mid = origin[k].y + row_height / 2;
    if (e.thickness > 0)
      cv::line(out, {origin[k].x, mid}, {origin[k].x + swatch, mid}, to_bgr(e.colour), std::max(2, e.thickness),
               cv::LINE_AA);
    if (e.marker_radius > 0)
      draw_marker(out, {origin[k].x + swatch / 2, mid}, std::max(2, e.marker_radius), e.colour, 0);
    put_text(out, e.label, {origin[k].x + swatch + gap, mid + text_size(e.label).height / 2});
  }
  return out;
}

// `picture` with the legend of `curves` below it (both padded white to one width).
inline cv::Mat with_legend(const cv::Mat& picture, const std::vector<OverlayCurve>& curves) {
  const cv::Mat legend = render_legend(curves, picture.cols);
  if (legend.empty()) return picture;
  cv::Mat out(picture.rows + legend.rows, legend.cols, CV_8UC3, cv::Scalar(255, 255, 255));
  picture.copyTo(out(cv::Rect(0, 0, picture.cols, picture.rows)));
  legend.copyTo(out(cv::Rect(0, picture.rows, legend.cols, legend.rows)));
  return out;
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
/// (anti-aliased, sub-pixel positions), and below it a legend of the labelled curves if any.
/// Throws efg::Error naming the path on failure.
/// @param path output file (PNG, say).
/// @param img gray background.
/// @param curves drawn in order, later ones on top; labelled ones listed in the legend.
/// @param scale 1..16 output pixels per image pixel.
inline void save_overlay(const std::string& path, const Eigen::ArrayXXd& img, const std::vector<OverlayCurve>& curves,
                         int scale = 1) {
  EFG_REQUIRE(scale >= 1 && scale <= 16, "save_overlay: scale = ", scale, ", expected 1..16");
  cv::Mat gray = detail::to_cv_gray(img, BitDepth::u8, "save_overlay", path), colour;
  if (scale > 1) cv::resize(gray, gray, cv::Size(), scale, scale, cv::INTER_NEAREST);
  cv::cvtColor(gray, colour, cv::COLOR_GRAY2BGR);
  detail::draw_curves(colour, curves, scale, "save_overlay");
  detail::write_cv(path, detail::with_legend(colour, curves), "save_overlay");
}

/// How save_colour_map colours values.
enum class ColourScale {
  automatic,   ///< diverging when lo < 0 < hi, sequential otherwise
  sequential,  ///< viridis, lo dark to hi bright
  diverging,   ///< blue (negative) - white (zero) - red (positive)
};

/// Axis ticks along the bottom and left edges of a colour map, in the field's own length unit.
struct FieldAxes {
  double pixel_size = 1;         ///< length of one input pixel
  Eigen::Vector2d origin{0, 0};  ///< (x, y) of the centre of pixel (row 0, col 0)
  bool y_up = false;             ///< y grows upwards (row 0 is the largest y), as in mechanics
  std::string unit = "px";       ///< written in the axis labels, "x [mm]"
};

/// The look of save_colour_map.
struct ColourMapOptions {
  std::string title;  ///< over the picture, with units: "sigma_xx [MPa]", "E_rr [-]"
  ColourScale colours = ColourScale::automatic;  ///< automatic: diverging when lo < 0 < hi
  int scale = 4;                    ///< output pixels per input pixel
  std::optional<FieldAxes> axes{};  ///< none: no axes
  std::vector<OverlayCurve> curves{};  ///< drawn on top as in save_overlay (legend if labelled)
  int bar_ticks = 5;                ///< about this many labelled values on the colour bar
};

namespace detail {

// The diverging map: white at zero, so the sign reads at a glance and "no strain / no stress"
// stands out; blue against red stays distinct for red-green colour blindness; lightness falls
// with |value| on both sides, so magnitude reads as depth of colour. Stops in sRGB, linear between.
inline cv::Vec3b diverging_colour(double u) {  // u in [0, 1], 0.5 = zero
  static constexpr double stops[5][3] = {
      {25, 55, 140}, {95, 145, 210}, {255, 255, 255}, {225, 115, 85}, {150, 20, 30}};
  const double at = std::clamp(u, 0.0, 1.0) * 4;
  const int k = std::min(3, static_cast<int>(at));
  const double f = at - k;
  double rgb[3];
  for (int i = 0; i < 3; ++i) rgb[i] = (1 - f) * stops[k][i] + f * stops[k + 1][i];
  return cv::Vec3b(static_cast<std::uint8_t>(std::lround(rgb[2])), static_cast<std::uint8_t>(std::lround(rgb[1])),
                   static_cast<std::uint8_t>(std::lround(rgb[0])));
}

// Maps values to colours over [lo, hi]. The diverging scale is symmetric about zero
// (+-max(|lo|, |hi|)) even for a lopsided range: equal magnitudes of either sign get equal
// depth of colour, and the bar shows the part of the scale that [lo, hi] covers.
class ColourScaleMap {
public:
  ColourScaleMap(double lo, double hi, ColourScale colours)
      : lo_(lo),
        hi_(hi),
        diverging_(colours == ColourScale::diverging || (colours == ColourScale::automatic && lo < 0 && hi > 0)),
        half_range_(std::max(std::abs(lo), std::abs(hi))) {
    cv::Mat ramp(256, 1, CV_8UC1);
    for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(i, 0) = static_cast<std::uint8_t>(i);
    cv::applyColorMap(ramp, viridis_, cv::COLORMAP_VIRIDIS);
  }
  bool diverging() const { return diverging_; }
  cv::Vec3b operator()(double v) const {
    v = std::clamp(v, lo_, hi_);
    if (diverging_) return diverging_colour(0.5 + 0.5 * v / half_range_);
    return viridis_.at<cv::Vec3b>(static_cast<int>(std::lround(255 * (v - lo_) / (hi_ - lo_))), 0);
  }

private:
  double lo_, hi_;
  bool diverging_;
  double half_range_;
  cv::Mat viridis_;
};

/// Where save_colour_map puts its parts (before the legend strip below).
struct ColourMapLayout {
  cv::Rect map;  ///< the enlarged field
  cv::Rect bar;  ///< the colour bar, hi at the top row, lo at the bottom row
  cv::Size canvas;
};

struct Tick {
  double value;
  int at;  ///< output pixel along the axis
  std::string text;
};

// Round values of an axis from `first` (pixel 0's centre) by `step` per input pixel over `n`
// pixels, at output pixel offset + scale * i + (scale - 1) / 2.
inline std::vector<Tick> axis_ticks(double first, double step, Index n, int scale, int offset) {
  const double a = first - 0.5 * step, b = first + (static_cast<double>(n) - 0.5) * step;
  std::vector<Tick> ticks;
  for (double v : round_ticks(std::min(a, b), std::max(a, b), 6)) {
    const double i = (v - first) / step;
    ticks.push_back({v, offset + static_cast<int>(std::lround(scale * i + (scale - 1) / 2.0)), format_number(v)});
  }
  return ticks;
}

inline std::vector<Tick> x_ticks(const FieldAxes& a, Index cols, int scale, int offset) {
  return axis_ticks(a.origin.x(), a.pixel_size, cols, scale, offset);
}
inline std::vector<Tick> y_ticks(const FieldAxes& a, Index rows, int scale, int offset) {
  return axis_ticks(a.origin.y(), a.y_up ? -a.pixel_size : a.pixel_size, rows, scale, offset);
}

// The colour bar's labels: lo and hi at its ends, round values between unless too close to them.
inline std::vector<Tick> bar_ticks(double lo, double hi, int target, cv::Rect bar) {
  auto row = [&](double v) { return bar.y + static_cast<int>(std::lround((hi - v) / (hi - lo) * (bar.height - 1))); };
  const int min_gap = text_size("0").height + 4;
  std::vector<Tick> ticks{{hi, row(hi), format_number(hi)}};
  const std::vector<double> round = round_ticks(lo, hi, target);
  for (auto v = round.rbegin(); v != round.rend(); ++v) {  // top down, as the bar is read
    const int r = row(*v);
    if (r - ticks.back().at >= min_gap && row(lo) - r >= min_gap)
      ticks.push_back({*v, r, format_number(*v)});
  }
  if (row(lo) > ticks.back().at) ticks.push_back({lo, row(lo), format_number(lo)});
  return ticks;
}

inline int widest(const std::vector<Tick>& ticks) {
  int w = 0;
  for (const Tick& t : ticks) w = std::max(w, text_size(t.text).width);
  return w;
}

constexpr int kBarWidth = 16, kTickLength = 4, kTextGap = 4;

inline ColourMapLayout colour_map_layout(Index rows, Index cols, double lo, double hi, const ColourMapOptions& o) {
  const int text_height = text_size("0").height;
  const cv::Size map(static_cast<int>(cols) * o.scale, static_cast<int>(rows) * o.scale);
  const int top = (o.title.empty() ? 0 : text_height + 14) + text_height / 2 + 4;  // room for the top bar label
  int left = 6, bottom = text_height / 2 + 4;
  if (o.axes) {
    left = 6 + text_height + 8 + widest(y_ticks(*o.axes, rows, o.scale, 0)) + kTextGap + kTickLength;
    bottom = kTickLength + kTextGap + text_height + 10 + text_height + 6;
  }
  const cv::Rect map_rect(left, top, map.width, map.height);
  const cv::Rect bar(map_rect.x + map.width + 12, top, kBarWidth, map.height);
  const int right = kTickLength + kTextGap + widest(bar_ticks(lo, hi, o.bar_ticks, bar)) + 8;
  const int width = std::max(bar.x + bar.width + right, left + text_size(o.title).width + 8);
  return {map_rect, bar, cv::Size(width, top + map.height + bottom)};
}

}  // namespace detail

/// Writes `values` as a colour map where `mask` is set (black elsewhere and at non-finite values),
/// enlarged options.scale times: viridis (lo dark to hi bright) or, for a signed range
/// (lo < 0 < hi, or ColourScale::diverging), blue - white at zero - red; a colour bar on the
/// right with round values, the title above, axis ticks in the field's length unit if
/// options.axes is set, the curves on top and their legend below. One fixed range across several
/// maps is what makes them comparable (the seed's Fig. 6). Throws efg::Error for an empty field,
/// a mask of another size, a range that is not finite lo < hi, or bad options.
/// @param path output file.
/// @param values the field per pixel, the size of `mask`.
/// @param mask where to colour.
/// @param lo, hi the colour bar's ends, finite, lo < hi; values outside are clamped.
/// @param options title, colour scale, magnification, axes, curves and bar ticks.
inline void save_colour_map(const std::string& path, const Eigen::ArrayXXd& values, const Mask& mask, double lo,
                            double hi, const ColourMapOptions& options = {}) {
  EFG_REQUIRE(values.size() > 0, "save_colour_map: values are ", values.rows(), " x ", values.cols(),
              ", expected a non-empty field");
  EFG_REQUIRE(values.rows() == mask.rows() && values.cols() == mask.cols(), "save_colour_map: values ", values.rows(),
              " x ", values.cols(), " and mask ", mask.rows(), " x ", mask.cols(), ", expected one size");
  EFG_REQUIRE(std::isfinite(lo) && std::isfinite(hi) && lo < hi, "save_colour_map: range [", lo, ", ", hi,
              "], expected finite lo < hi");
  EFG_REQUIRE(options.scale >= 1 && options.scale <= 16, "save_colour_map: scale = ", options.scale, ", expected 1..16");
  EFG_REQUIRE(options.bar_ticks >= 2 && options.bar_ticks <= 20, "save_colour_map: bar_ticks = ", options.bar_ticks,
              ", expected 2..20");
  EFG_REQUIRE(!options.axes || (std::isfinite(options.axes->pixel_size) && options.axes->pixel_size > 0 &&
                                options.axes->origin.allFinite()),
              "save_colour_map: axes pixel_size = ", options.axes ? options.axes->pixel_size : 0.0,
              ", expected finite > 0 (and a finite origin)");
  EFG_REQUIRE(values.rows() * options.scale <= 16384 && values.cols() * options.scale <= 16384, "save_colour_map: ",
              values.rows(), " x ", values.cols(), " pixels at scale ", options.scale, " exceed 16384 a side");
  const detail::ColourMapLayout layout = detail::colour_map_layout(values.rows(), values.cols(), lo, hi, options);
  const detail::ColourScaleMap colour_of(lo, hi, options.colours);
  const int rows = static_cast<int>(values.rows()), cols = static_cast<int>(values.cols());
  cv::Mat map(rows, cols, CV_8UC3);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const double v = values(r, c);
      map.at<cv::Vec3b>(r, c) = mask(r, c) && std::isfinite(v) ? colour_of(v) : cv::Vec3b(0, 0, 0);
    }
  if (options.scale > 1) cv::resize(map, map, cv::Size(), options.scale, options.scale, cv::INTER_NEAREST);
  cv::Mat out(layout.canvas, CV_8UC3, cv::Scalar(255, 255, 255));
  map.copyTo(out(layout.map));
  detail::draw_curves(out, options.curves, options.scale, "save_colour_map", layout.map.tl());

  // Colour bar: one row per output pixel, hi at the top, framed, round values beside it.
  const cv::Rect& bar = layout.bar;
  for (int r = 0; r < bar.height; ++r)
    out(cv::Rect(bar.x, bar.y + r, bar.width, 1)) = colour_of(hi - (hi - lo) * r / std::max(1, bar.height - 1));
  const int text_height = detail::text_size("0").height;
  for (const detail::Tick& t : detail::bar_ticks(lo, hi, options.bar_ticks, bar)) {
    const int x = bar.x + bar.width;
    cv::line(out, {x, t.at}, {x + detail::kTickLength - 1, t.at}, detail::kInk, 1);
    detail::put_text(out, t.text, {x + detail::kTickLength + detail::kTextGap, t.at + text_height / 2});
  }
  if (!options.title.empty()) detail::put_text(out, options.title, {layout.map.x, text_height + 6});

  if (options.axes) {
    const FieldAxes& a = *options.axes;
    const cv::Rect& m = layout.map;
    const int below = m.y + m.height;
    for (const detail::Tick& t : detail::x_ticks(a, values.cols(), options.scale, m.x)) {
      cv::line(out, {t.at, below}, {t.at, below + detail::kTickLength - 1}, detail::kInk, 1);
      const int w = detail::text_size(t.text).width;
      detail::put_text(out, t.text, {t.at - w / 2, below + detail::kTickLength + detail::kTextGap + text_height});
    }
    const std::string x_label = "x [" + a.unit + "]", y_label = "y [" + a.unit + "]";
    detail::put_text(out, x_label,
                     {m.x + (m.width - detail::text_size(x_label).width) / 2, layout.canvas.height - 6});
    for (const detail::Tick& t : detail::y_ticks(a, values.rows(), options.scale, m.y)) {
      cv::line(out, {m.x - detail::kTickLength, t.at}, {m.x - 1, t.at}, detail::kInk, 1);
      const int w = detail::text_size(t.text).width;
      detail::put_text(out, t.text, {m.x - detail::kTickLength - detail::kTextGap - w, t.at + text_height / 2});
    }
    // The y label reads bottom to top: drawn on its own strip, then turned.
    const cv::Size y_size = detail::text_size(y_label);
    cv::Mat strip(y_size.height + 6, y_size.width + 2, CV_8UC3, cv::Scalar(255, 255, 255));
    detail::put_text(strip, y_label, {1, y_size.height + 2});
    cv::rotate(strip, strip, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int y0 = std::max(0, m.y + (m.height - strip.rows) / 2);
    if (y0 + strip.rows <= out.rows && strip.cols + 2 <= m.x) strip.copyTo(out(cv::Rect(2, y0, strip.cols, strip.rows)));
  }
  detail::write_cv(path, detail::with_legend(out, options.curves), "save_colour_map");
}

/// Convenience overload: closed[k] says whether polylines[k] is closed (all closed if empty);
/// colours cycle through red, green, blue, yellow, magenta, cyan.
/// @param path output file.
/// @param img gray background.
/// @param polylines curves in pixel coordinates.
/// @param closed one flag per polyline, or none (all closed).
/// @param scale 1..16 output pixels per image pixel.
inline void save_overlay(const std::string& path, const Eigen::ArrayXXd& img, const std::vector<Contour>& polylines,
                         const std::vector<bool>& closed = {}, int scale = 1) {
  EFG_REQUIRE(closed.empty() || closed.size() == polylines.size(), "save_overlay: ", closed.size(),
              " closed flags for ", polylines.size(), " polylines, expected none or one each");
  static constexpr std::array<Rgb, 6> palette{
      {{255, 0, 0}, {0, 200, 0}, {0, 90, 255}, {255, 220, 0}, {255, 0, 255}, {0, 220, 220}}};
  std::vector<OverlayCurve> curves;
  for (std::size_t k = 0; k < polylines.size(); ++k) {
    OverlayCurve curve;
    curve.points = polylines[k];
    curve.closed = closed.empty() ? true : static_cast<bool>(closed[k]);
    curve.colour = palette[k % palette.size()];
    curves.push_back(std::move(curve));
  }
  save_overlay(path, img, curves, scale);
}

}  // namespace efg::vision
