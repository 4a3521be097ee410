// The leg phantom: a procedural labelled slice stack of a right thigh and shank, with the femur,
// patella, tibia and fibula, the paper's six knee muscles, fat and skin, in the frame of
// leg_skeleton. Sizes and their sources: docs/model.md ("The phantom").
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sinew/core/error.hpp"
#include "sinew/io/slice_stack.hpp"
#include "sinew/model/leg.hpp"

namespace sinew::model {

/// Resolution and extent of the phantom.
struct PhantomOptions {
  double pixel = 0.001;          ///< in-plane spacing [m]
  double slice_spacing = 0.005;  ///< [m]
  double top = -0.06;            ///< world z of the first slice [m]
  double bottom = -0.72;         ///< lowest z a slice may have [m]
  double field = 0.23;           ///< width and height of a slice [m], centred on the leg's axis
};

/// The phantom's labels.
struct PhantomLabels {
  static constexpr std::uint8_t background = 0, femur = 1, tibia = 2, fibula = 3, patella = 4, fat = 20, skin = 21;
  static constexpr std::uint8_t first_muscle = 10;  ///< phantom_muscles()[i] has label first_muscle + i
};

/// One muscle of the phantom: an elliptic section whose centre runs straight from (x0, y0) at
/// z_top to (x1, y1) at z_bottom [m]. One half-axis points away from the femur's axis (radial),
/// the other across it (tangential, `aspect` times as long). Along the muscle both scale by the
/// spindle profile p(s) = 0.4 + 0.6 sin(pi s), s = 0 at the top and 1 at the bottom, and the
/// peak size is set so that the volume equals the muscle's mass in knee_muscle_table (Ward et al.
/// 2009) over the density 1060 kg/m^3 (Mendez & Keys 1960).
struct PhantomMuscle {
  const char* name;
  double z_top, z_bottom, x0, y0, x1, y1, aspect;
};

/// The six muscles (world frame of leg_skeleton: x lateral, y anterior, z up, hip at 0, knee at
/// z = -0.4222). The quadriceps heads end above the patella, the biceps heads behind the knee;
/// their attachment bones come from knee_muscle_table.
inline std::vector<PhantomMuscle> phantom_muscles() {
  return {
      {"biceps_femoris_long", -0.07, -0.47, -0.020, -0.060, 0.020, -0.048, 1.3},
      {"biceps_femoris_short", -0.22, -0.435, 0.018, -0.022, 0.040, -0.030, 1.1},
      {"rectus_femoris", -0.07, -0.375, 0.0, 0.061, 0.0, 0.057, 1.4},
      {"vastus_lateralis", -0.10, -0.385, 0.049, 0.0087, 0.049, 0.0087, 1.9},
      {"vastus_medialis", -0.15, -0.39, -0.0423, 0.0154, -0.0423, 0.0154, 1.5},
      {"vastus_intermedius", -0.12, -0.38, 0.0, 0.029, 0.0, 0.029, 1.67},
  };
}

/// Mean of p(s)^2 over s in [0, 1] for p = 0.4 + 0.6 sin(pi s): 0.16 + 0.96/pi + 0.18.
inline constexpr double phantom_profile_mean_square = 0.16 + 0.96 / M_PI + 0.18;

/// Peak radial half-axis h [m] of phantom muscle `pm` of mass `mass` [kg]: the volume
/// pi h (aspect h) L mean(p^2) equals mass / 1060.
inline double phantom_peak_radial(const PhantomMuscle& pm, double mass) {
  const double length = pm.z_top - pm.z_bottom;
  return std::sqrt(mass / 1060.0 / (M_PI * pm.aspect * length * phantom_profile_mean_square));
}

namespace detail {

/// Piecewise-linear interpolation of (z, value) knots given from the top down.
inline double knots(const std::vector<std::array<double, 2>>& k, double z) {
  if (z >= k.front()[0]) return k.front()[1];
  for (std::size_t i = 1; i < k.size(); ++i)
    if (z >= k[i][0]) {
      const double t = (k[i - 1][0] - z) / (k[i - 1][0] - k[i][0]);
      return k[i - 1][1] + t * (k[i][1] - k[i - 1][1]);
    }
  return k.back()[1];
}

}  // namespace detail

/// The phantom's outer radius (skin surface) at height z [m]: a circle centred on the leg's axis
/// through thigh, knee and calf circumferences (docs/model.md).
inline double phantom_skin_radius(double z) {
  static const std::vector<std::array<double, 2>> k = {{-0.06, 0.097}, {-0.20, 0.089},   {-0.33, 0.079},
                                                       {-0.39, 0.068}, {-0.4222, 0.064}, {-0.47, 0.062},
                                                       {-0.55, 0.062}, {-0.65, 0.057},   {-0.75, 0.049}};
  return detail::knots(k, z);
}

/// Generates the phantom: slices from opts.top downwards every opts.slice_spacing to above
/// opts.bottom, labelled with PhantomLabels, the manifest filled in (its slice list empty; see
/// io::write_slice_stack). Throws std::logic_error if two tissues claim one pixel (a fault of the
/// geometry, which the tests exclude for the default options).
inline io::SliceStack leg_phantom(const PhantomOptions& o = {}) {
  sinew::detail::require(o.pixel > 0 && o.slice_spacing > 0 && o.field > 0 && o.top > o.bottom,
                         "leg_phantom: needs positive spacings and field, and top above bottom");
  using L = PhantomLabels;
  const double knee = -de_leva_thigh.length, skin = 0.0018;
  const int n = int(std::lround(o.field / o.pixel));
  const int slices = int(std::floor((o.top - o.bottom) / o.slice_spacing + 1e-9)) + 1;
  io::SliceStack st;
  io::Manifest& m = st.manifest;
  m.version = 1;
  m.spacing = {o.pixel, o.pixel, o.slice_spacing};
  m.origin = {-0.5 * n * o.pixel, 0.5 * n * o.pixel, o.top};
  using io::TissueKind;
  m.labels[L::background] = {TissueKind::background, "background", 0};
  m.labels[L::femur] = {TissueKind::bone, "femur", 0};
  m.labels[L::tibia] = {TissueKind::bone, "tibia", 0};
  m.labels[L::fibula] = {TissueKind::bone, "fibula", 0};
  m.labels[L::patella] = {TissueKind::bone, "patella", 0};
  m.labels[L::fat] = {TissueKind::fat, "fat", 0};
  m.labels[L::skin] = {TissueKind::skin, "skin", 0};
  const std::vector<PhantomMuscle> muscles = phantom_muscles();
  const std::vector<KneeMuscle<double>> table = knee_muscle_table<double>();
  std::vector<double> peak;
  for (std::size_t i = 0; i < muscles.size(); ++i) {
    m.labels[int(L::first_muscle + i)] = {TissueKind::muscle, muscles[i].name, 0};
    const KneeMuscle<double>* km = find_knee_muscle(table, muscles[i].name);
    if (km == nullptr)
      throw std::logic_error(std::string("leg_phantom: ") + muscles[i].name + " is not in the muscle table");
    peak.push_back(phantom_peak_radial(muscles[i], km->mass));
  }
  st.size = {n, n, slices};
  st.labels.assign(std::size_t(n) * std::size_t(n) * std::size_t(slices), L::background);
  for (int k = 0; k < slices; ++k) {
    const double z = o.top - k * o.slice_spacing;
    const double R = phantom_skin_radius(z);
    // bone sections: femur shaft above the knee; tibia (wider at the plateau), fibula and the
    // patella (an ellipsoid 4.5 cm high in front of the knee) below and at it
    const double tibia_r = 0.016 + 0.014 * std::max(0.0, 1 - (knee - z) / 0.06);
    const double fibula_r = z > knee - 0.045 ? 0.011 : 0.007;
    const double pz = (z - (knee + 0.0175)) / 0.0225, pf = pz * pz < 1 ? std::sqrt(1 - pz * pz) : 0;
    // each muscle's section in this slice: centre, radial direction, half-axes (0: absent)
    struct Section {
      double cx, cy, ux, uy, h, w;
    };
    std::vector<Section> sec;
    for (std::size_t q = 0; q < muscles.size(); ++q) {
      const PhantomMuscle& pm = muscles[q];
      if (z > pm.z_top || z < pm.z_bottom) {
        sec.push_back({0, 0, 1, 0, 0, 0});
        continue;
      }
      const double s = (pm.z_top - z) / (pm.z_top - pm.z_bottom), p = 0.4 + 0.6 * std::sin(M_PI * s);
      const double cx = pm.x0 + s * (pm.x1 - pm.x0), cy = pm.y0 + s * (pm.y1 - pm.y0), cr = std::hypot(cx, cy);
      sec.push_back({cx, cy, cx / cr, cy / cr, peak[q] * p, pm.aspect * peak[q] * p});
    }
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const double x = m.origin[0] + (i + 0.5) * o.pixel, y = m.origin[1] - (j + 0.5) * o.pixel;
        std::uint8_t label = L::background;
        int claims = 0;
        auto claim = [&](bool in, std::uint8_t l) {
          if (!in) return;
          if (claims++ > 0)
            throw std::logic_error("leg_phantom: " + m.labels[label].name + " and " + m.labels[l].name +
                                   " overlap at z = " + std::to_string(z) + " m, pixel (" + std::to_string(i) + ", " +
                                   std::to_string(j) + ")");
          label = l;
        };
        const double r = std::sqrt(x * x + y * y);
        claim(z >= knee && r <= 0.014, L::femur);
        claim(z < knee && r <= tibia_r, L::tibia);
        claim(z < knee - 0.015 && (x - 0.036) * (x - 0.036) + (y + 0.016) * (y + 0.016) <= fibula_r * fibula_r,
              L::fibula);
        claim(pf > 0 && std::pow(x / (0.021 * pf), 2) + std::pow((y - 0.048) / (0.010 * pf), 2) <= 1, L::patella);
        for (std::size_t q = 0; q < sec.size(); ++q) {
          const Section& c = sec[q];
          if (c.h == 0) continue;
          const double dx = x - c.cx, dy = y - c.cy;
          const double a = (dx * c.ux + dy * c.uy) / c.h, b = (dy * c.ux - dx * c.uy) / c.w;
          claim(a * a + b * b <= 1, std::uint8_t(L::first_muscle + q));
        }
        if (claims > 0 && r > R - skin - 0.002)
          throw std::logic_error("leg_phantom: " + m.labels[label].name +
                                 " comes within 2 mm of the skin at z = " + std::to_string(z) + " m");
        if (claims == 0 && r <= R) label = r > R - skin ? L::skin : L::fat;
        st.labels[(std::size_t(k) * std::size_t(n) + std::size_t(j)) * std::size_t(n) + std::size_t(i)] = label;
      }
  }
  return st;
}

}  // namespace sinew::model
