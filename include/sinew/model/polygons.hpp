// Polygons from slices, after the paper (section 2): reduce the slices, then cast K rays from
// each tissue region's centre and take each ray's crossing of the region's border, with
// sub-pixel accuracy, as a polygon vertex.
#pragma once

#include <array>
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
  sinew::detail::require(slices > 0 && every >= 1, "every_nth_slice: needs slices > 0 and every >= 1");
  std::vector<int> out;
  for (int z = 0; z < slices; z += every) out.push_back(z);
  return out;
}

/// Step 1: `count` slices (2 <= count <= slices) spread evenly from the first to the last.
inline std::vector<int> evenly_spaced_slices(int slices, int count) {
  sinew::detail::require(count >= 2 && count <= slices, "evenly_spaced_slices: count must be 2.." +
                                                            std::to_string(slices) + ", not " + std::to_string(count));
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

/// Which labels a test counts as inside: mask[label].
using LabelMask = std::array<bool, 256>;

namespace detail {

/// The indicator of the labels in `mask` (1 inside, 0 outside) interpolated bilinearly between
/// pixel centres; 0 beyond the image.
struct Indicator {
  const std::uint8_t* labels;
  int width, height;
  LabelMask mask;
  double operator()(const Eigen::Vector2d& p) const {
    const double u = p.x() - 0.5, v = p.y() - 0.5;
    const int i = int(std::floor(u)), j = int(std::floor(v));
    const double fu = u - i, fv = v - j;
    auto in = [&](int a, int b) {
      return a >= 0 && b >= 0 && a < width && b < height &&
                     mask[labels[std::size_t(b) * std::size_t(width) + std::size_t(a)]]
                 ? 1.0
                 : 0.0;
    };
    return (1 - fu) * (1 - fv) * in(i, j) + fu * (1 - fv) * in(i + 1, j) + (1 - fu) * fv * in(i, j + 1) +
           fu * fv * in(i + 1, j + 1);
  }
  bool inside(const Eigen::Vector2d& p) const { return (*this)(p) >= 0.5; }
};

/// The crossing of the 1/2 level in (lo, hi] on the ray c + t d, inside at lo and outside at hi,
/// by bisection to well below a pixel.
inline double bisect_exit(const Indicator& f, const Eigen::Vector2d& c, const Eigen::Vector2d& d, double lo,
                          double hi) {
  for (int b = 0; b < 40; ++b) {
    const double mid = 0.5 * (lo + hi);
    if (f.inside(c + mid * d))
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

inline constexpr double march_step = 0.25;  ///< [pixels]

inline std::string ray_name(int k, int rays) {
  return "ray " + std::to_string(k) + " of " + std::to_string(rays) + " (at " +
         std::to_string(int(std::lround(360.0 * k / rays))) + " deg)";
}

}  // namespace detail

/// A mask of one label.
inline LabelMask label_mask(std::uint8_t label) {
  LabelMask m{};
  m[label] = true;
  return m;
}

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
  const detail::Indicator f{labels, width, height, label_mask(label)};
  if (!f.inside(poly.centre))
    throw InvalidInput(what + ": the region's centre (" + std::to_string(poly.centre.x()) + ", " +
                       std::to_string(poly.centre.y()) + ") lies outside it: the region is not star-shaped");
  const double reach = std::hypot(double(width), double(height)) + 2, step = detail::march_step;
  for (int k = 0; k < rays; ++k) {
    const double th = 2 * M_PI * k / rays;
    const Eigen::Vector2d d(std::cos(th), std::sin(th));
    double exit = -1;
    bool inside = true;
    for (double t = step; t <= reach; t += step) {
      const bool now = f.inside(poly.centre + t * d);
      if (inside && !now && exit < 0) exit = detail::bisect_exit(f, poly.centre, d, t - step, t);
      if (!inside && now)
        throw InvalidInput(what + ": " + detail::ray_name(k, rays) +
                           " leaves the region and enters it again: the region is not star-shaped from its "
                           "centre, which the radial polygons assume");
      inside = now;
    }
    poly.vertices.push_back(poly.centre + exit * d);
  }
  return poly;
}

/// One fat ray's ends, as distances [pixels] from the ray's start.
struct FatRay {
  double inner = 0;  ///< the outermost crossing of a bone or muscle border (leaving it)
  double outer = 0;  ///< the leg's border (skin to background)
};

/// The fat's rays in one slice, after the paper: `rays` rays from `centre` (pixel units; the knee
/// model takes the centroid of the leg's section) at angles 2 pi k / rays. On each, the inner end
/// is the crossing of a bone or muscle border (labels in `solid`) nearest the skin, that is the
/// last one leaving them, and the outer end the border of the leg (labels in `leg`, everything but
/// background). Throws InvalidInput naming `what` and the ray if the centre is outside the leg,
/// the ray leaves the leg and enters it again (the leg is not star-shaped from the centre), or the
/// ray meets no bone or muscle.
inline std::vector<FatRay> fat_rays(const std::uint8_t* labels, int width, int height, const Eigen::Vector2d& centre,
                                    int rays, const LabelMask& solid, const LabelMask& leg, const std::string& what) {
  sinew::detail::require(rays >= 3, what + ": needs at least 3 rays");
  const detail::Indicator in_leg{labels, width, height, leg}, in_solid{labels, width, height, solid};
  if (!in_leg.inside(centre)) throw InvalidInput(what + ": the rays' centre lies outside the leg");
  const double reach = std::hypot(double(width), double(height)) + 2, step = detail::march_step;
  std::vector<FatRay> out;
  for (int k = 0; k < rays; ++k) {
    const double th = 2 * M_PI * k / rays;
    const Eigen::Vector2d d(std::cos(th), std::sin(th));
    FatRay r{-1, -1};
    bool leg_now = true, solid_now = in_solid.inside(centre);
    for (double t = step; t <= reach; t += step) {
      const Eigen::Vector2d p = centre + t * d;
      const bool leg_next = in_leg.inside(p), solid_next = in_solid.inside(p);
      if (solid_now && !solid_next && r.outer < 0) r.inner = detail::bisect_exit(in_solid, centre, d, t - step, t);
      if (leg_now && !leg_next && r.outer < 0) r.outer = detail::bisect_exit(in_leg, centre, d, t - step, t);
      if (!leg_now && leg_next)
        throw InvalidInput(what + ": " + detail::ray_name(k, rays) +
                           " leaves the leg and enters it again: the leg is not star-shaped from the rays' centre");
      leg_now = leg_next, solid_now = solid_next;
    }
    if (r.inner < 0) throw InvalidInput(what + ": " + detail::ray_name(k, rays) + " meets no bone or muscle");
    // a muscle that reaches the skin leaves no fat on this ray
    out.push_back({r.inner, std::max(r.inner, r.outer)});
  }
  return out;
}

}  // namespace sinew::model
