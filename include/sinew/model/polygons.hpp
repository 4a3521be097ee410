// Polygons from slices, after the paper (section 2): reduce the slices, then cast K rays from
// each tissue region's centre and take each ray's crossing of the region's border, with
// sub-pixel accuracy, as a polygon vertex.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sinew/core/error.hpp"
#include "sinew/io/slice_stack.hpp"

namespace sinew::model {

/// Step 1: the slices to keep, every `every`-th from the first (every >= 1).
inline std::vector<int> every_nth_slice(int slices, int every) {
  detail::require(slices > 0 && every >= 1, "every_nth_slice: needs slices > 0 and every >= 1");
  std::vector<int> out;
  for (int z = 0; z < slices; z += every) out.push_back(z);
  return out;
}

/// Step 1: `count` slices (2 <= count <= slices) spread evenly from the first to the last.
inline std::vector<int> evenly_spaced_slices(int slices, int count) {
  detail::require(count >= 2 && count <= slices, "evenly_spaced_slices: count must be 2.." + std::to_string(slices) +
                                                     ", not " + std::to_string(count));
  std::vector<int> out;
  for (int k = 0; k < count; ++k) out.push_back(int(std::lround(double(k) * double(slices - 1) / double(count - 1))));
  return out;
}

/// A region's polygon in one slice, in pixel units (x right, y down, pixel (i, j) centred at
/// (i + 0.5, j + 0.5)): its centre and one vertex per ray, ray k at angle 2 pi k / K.
struct RadialPolygon {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector2d> vertices;
};

namespace detail {

/// The region's indicator (1 inside, 0 outside) interpolated bilinearly between pixel centres;
/// 0 beyond the image.
struct Indicator {
  const std::uint8_t* labels;
  int width, height;
  std::uint8_t label;
  double operator()(const Eigen::Vector2d& p) const {
    const double u = p.x() - 0.5, v = p.y() - 0.5;
    const int i = int(std::floor(u)), j = int(std::floor(v));
    const double fu = u - i, fv = v - j;
    auto in = [&](int a, int b) {
      return a >= 0 && b >= 0 && a < width && b < height &&
                     labels[std::size_t(b) * std::size_t(width) + std::size_t(a)] == label
                 ? 1.0
                 : 0.0;
    };
    return (1 - fu) * (1 - fv) * in(i, j) + fu * (1 - fv) * in(i + 1, j) + (1 - fu) * fv * in(i, j + 1) +
           fu * fv * in(i + 1, j + 1);
  }
};

}  // namespace detail

/// Step 2: the polygon of the region of `label` in one slice (labels row by row, `width` x
/// `height`), with `rays` >= 3 rays from the region's centroid. The border is the 1/2 level of the
/// region's bilinearly interpolated indicator, which passes between the last pixel centre inside
/// and the first outside: a ray's vertex is where the indicator falls through 1/2, found by
/// marching in quarter-pixel steps and bisecting. A ray that crosses the border more than once
/// (out, in again) means the region is not star-shaped from its centre, which the paper's method
/// assumes: that throws InvalidInput naming `what` (slice and tissue) and the ray, as does a
/// label with no pixel or a centre outside its region.
inline RadialPolygon radial_polygon(const std::uint8_t* labels, int width, int height, std::uint8_t label, int rays,
                                    const std::string& what) {
  sinew::detail::require(rays >= 3, what + ": needs at least 3 rays");
  RadialPolygon poly;
  long count = 0;
  for (int j = 0; j < height; ++j)
    for (int i = 0; i < width; ++i)
      if (labels[std::size_t(j) * std::size_t(width) + std::size_t(i)] == label) {
        poly.centre += Eigen::Vector2d(i + 0.5, j + 0.5);
        ++count;
      }
  if (count == 0) throw InvalidInput(what + ": no pixel has label " + std::to_string(int(label)));
  poly.centre /= double(count);
  const detail::Indicator f{labels, width, height, label};
  if (f(poly.centre) < 0.5)
    throw InvalidInput(what + ": the region's centre (" + std::to_string(poly.centre.x()) + ", " +
                       std::to_string(poly.centre.y()) + ") lies outside it: the region is not star-shaped");
  const double reach = std::hypot(double(width), double(height)) + 2, step = 0.25;
  for (int k = 0; k < rays; ++k) {
    const double th = 2 * M_PI * k / rays;
    const Eigen::Vector2d d(std::cos(th), std::sin(th));
    double exit = -1;
    bool inside = true;
    for (double t = step; t <= reach; t += step) {
      const bool now = f(poly.centre + t * d) >= 0.5;
      if (inside && !now) {
        if (exit < 0) {
          // the crossing lies in (t - step, t]: bisect
          double lo = t - step, hi = t;
          for (int b = 0; b < 40; ++b) {
            const double mid = 0.5 * (lo + hi);
            if (f(poly.centre + mid * d) >= 0.5)
              lo = mid;
            else
              hi = mid;
          }
          exit = 0.5 * (lo + hi);
        }
      } else if (!inside && now) {
        throw InvalidInput(what + ": ray " + std::to_string(k) + " of " + std::to_string(rays) + " (at " +
                           std::to_string(int(std::lround(th * 180 / M_PI))) +
                           " deg) leaves the region and enters it again: the region is not star-shaped from its "
                           "centre, which the radial polygons assume");
      }
      inside = now;
    }
    poly.vertices.push_back(poly.centre + exit * d);
  }
  return poly;
}

}  // namespace sinew::model
