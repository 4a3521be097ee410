// MuscleSurface: a closed lattice of vertex rings around each spring muscle's axis, carried
// along the axis by parallel transport and scaled so that each ring keeps the volume it stands
// for (the paper's volume-preserving muscle surface).
#pragma once

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sinew/core/error.hpp"
#include "sinew/core/view.hpp"
#include "sinew/kernels/surface.hpp"
#include "sinew/skeleton/skeleton.hpp"

namespace sinew {

/// The rest cross-section of one muscle's rings.
template <class S>
struct SurfaceSpec {
  index ring_vertices = 12;  ///< vertices per ring, >= 3
  S radius_a = S(0.02);      ///< ellipse half-axis along the reference direction [m]
  S radius_b = S(0.015);     ///< the other half-axis [m]
  /// Optional: one polygon per ring (segments + 1 of them, ring_vertices points each, counter-
  /// clockwise about the axis), in the ring's (n, b) frame [m]; overrides the ellipse.
  std::vector<std::vector<Eigen::Matrix<S, 2, 1>>> sections;
  /// Optional: the rings in world coordinates at the rest pose (segments + 1 rings of
  /// ring_vertices points, counter-clockwise about the axis), e.g. polygons from slices; each is
  /// taken into its ring's rest (n, b) frame, its part along the axis dropped. Overrides
  /// `sections` and the ellipse.
  std::vector<std::vector<Eigen::Matrix<S, 3, 1>>> rest_rings;
  /// World direction of the first half-axis at rest; projected normal to the axis.
  Eigen::Matrix<S, 3, 1> reference = {1, 0, 0};
};

/// Where one muscle's axis points lie in a tissue's point arrays.
struct ChainLayout {
  std::string name;
  index first = 0;         ///< first axis point
  index segments = 1;      ///< the chain has segments + 1 points
  index origin_bone = -1;  ///< bone of the first point, or -1 if it is free
};

/// The surfaces of a set of muscle chains (a SpringMuscle's, see SpringMuscle::set_surfaces). Vertices of muscle m:
/// rings 0..segments of ring_vertices each, then the two cap centres (the axis ends). Triangles face outward.
template <class S>
class MuscleSurface {
 public:
  using vec3 = Eigen::Matrix<S, 3, 1>;
  using vec2 = Eigen::Matrix<S, 2, 1>;

  /// Builds the surfaces on the muscles' rest axes `axis` at the bone poses `poses`. Throws
  /// InvalidInput for a bad spec.
  MuscleSurface(std::vector<ChainLayout> chains, std::vector<SurfaceSpec<S>> specs, Points<const S> axis,
                const Pose<S>* poses)
      : chains_(std::move(chains)), specs_(std::move(specs)) {
    detail::require(static_cast<index>(specs_.size()) == muscle_count(),
                    "MuscleSurface: one SurfaceSpec per muscle needed, got " + std::to_string(specs_.size()));
    index v = 0;
    for (index m = 0; m < muscle_count(); ++m) {
      SurfaceSpec<S>& sp = specs_[static_cast<std::size_t>(m)];
      const std::string who = "muscle '" + chain(m).name + "' surface: ";
      const index rings = chain(m).segments + 1, K = sp.ring_vertices;
      detail::require(K >= 3, who + "needs at least 3 vertices per ring");
      if (!sp.rest_rings.empty()) {
        detail::require(static_cast<index>(sp.rest_rings.size()) == rings, who + "needs one rest ring per axis point");
        for (const auto& ring : sp.rest_rings)
          detail::require(static_cast<index>(ring.size()) == K, who + "every rest ring needs ring_vertices points");
        sp.sections.assign(static_cast<std::size_t>(rings), std::vector<vec2>(static_cast<std::size_t>(K)));
      } else if (sp.sections.empty()) {
        detail::require(sp.radius_a > 0 && sp.radius_b > 0, who + "radii must be > 0");
        std::vector<vec2> ellipse;
        for (index k = 0; k < K; ++k) {
          const S th = S(2 * M_PI) * S(k) / S(K);
          ellipse.push_back(vec2(sp.radius_a * std::cos(th), sp.radius_b * std::sin(th)));
        }
        sp.sections.assign(static_cast<std::size_t>(rings), ellipse);
      }
      detail::require(static_cast<index>(sp.sections.size()) == rings, who + "needs one section per ring");
      for (const auto& sec : sp.sections)
        detail::require(static_cast<index>(sec.size()) == K, who + "every section needs ring_vertices points");
      first_vertex_.push_back(v);
      v += rings * K + 2;
    }
    first_vertex_.push_back(v);
    x_.assign(static_cast<std::size_t>(v), S(0));
    y_ = x_;
    z_ = x_;
    build_triangles();
    // rest lengths per ring, the reference normal of ring 0 in its bone's frame
    for (index m = 0; m < muscle_count(); ++m) {
      const index f = chain(m).first, n = chain(m).segments;
      std::vector<S> seg(static_cast<std::size_t>(n));
      for (index j = 0; j < n; ++j) seg[static_cast<std::size_t>(j)] = (axis.get(f + j + 1) - axis.get(f + j)).norm();
      ring_rest_.push_back(ring_lengths(seg));
      const vec3 t0 = (axis.get(f + 1) - axis.get(f)).normalized();
      vec3 n0 = specs_[static_cast<std::size_t>(m)].reference;
      n0 -= t0 * t0.dot(n0);
      detail::require(n0.norm() > S(1e-6),
                      "muscle '" + chain(m).name + "' surface: reference direction is parallel to the axis");
      n0.normalize();
      const index bone = chain(m).origin_bone;
      n0_local_.push_back(bone >= 0 ? vec3(poses[bone].R.transpose() * n0) : n0);
      n0_free_.push_back(n0);
      t0_free_.push_back(t0);
      SurfaceSpec<S>& sp = specs_[static_cast<std::size_t>(m)];
      if (!sp.rest_rings.empty())
        walk_frames(axis, f, n, n0, [&](index i, const vec3& nrm, const vec3& b) {
          const auto ui = static_cast<std::size_t>(i);
          for (std::size_t k = 0; k < sp.rest_rings[ui].size(); ++k) {
            const vec3 d = sp.rest_rings[ui][k] - axis.get(f + i);
            sp.sections[ui][k] = vec2(d.dot(nrm), d.dot(b));
          }
        });
    }
    update(axis, poses);
    for (index m = 0; m < muscle_count(); ++m) rest_volume_.push_back(volume(m));
  }

  /// Places every vertex for the axis points `axis` and bone poses `poses`.
  void update(Points<const S> axis, const Pose<S>* poses) {
    for (index m = 0; m < muscle_count(); ++m) update(axis, poses, m);
  }

  /// Places the vertices of muscle m only.
  void update(Points<const S> axis, const Pose<S>* poses, index m) {
    const Points<S> out{x_.data(), y_.data(), z_.data(), index(x_.size())};
    {
      const auto um = static_cast<std::size_t>(m);
      const SurfaceSpec<S>& sp = specs_[um];
      const index f = chain(m).first, n = chain(m).segments, K = sp.ring_vertices;
      const index v0 = first_vertex_[um];
      // segment lengths and the length each ring covers
      std::vector<S> seg(static_cast<std::size_t>(n));
      for (index j = 0; j < n; ++j) seg[static_cast<std::size_t>(j)] = (axis.get(f + j + 1) - axis.get(f + j)).norm();
      const std::vector<S> ring = ring_lengths(seg);
      // the frame of ring 0: its origin bone's rotation, or transported in time for a free end
      vec3 t = tangent(axis, f, n, 0);
      const index bone = chain(m).origin_bone;
      vec3 nrm = bone >= 0 ? vec3(poses[bone].R * n0_local_[um]) : kernels::transport(n0_free_[um], t0_free_[um], t);
      nrm -= t * t.dot(nrm);
      nrm.normalize();
      if (bone < 0) n0_free_[um] = nrm, t0_free_[um] = t;
      walk_frames(axis, f, n, nrm, [&](index i, const vec3& ni, const vec3& b) {
        // scale the section, place its vertices
        const auto ui = static_cast<std::size_t>(i);
        const S s = kernels::volume_scale(ring_rest_[um][ui], ring[ui]);
        const vec3 c = axis.get(f + i);
        for (index k = 0; k < K; ++k) {
          const vec2& p = sp.sections[ui][static_cast<std::size_t>(k)];
          out.set(v0 + i * K + k, vec3(c + s * (p(0) * ni + p(1) * b)));
        }
      });
      out.set(v0 + (n + 1) * K, axis.get(f));
      out.set(v0 + (n + 1) * K + 1, axis.get(f + n));
    }
  }

  index muscle_count() const { return static_cast<index>(chains_.size()); }
  /// Vertices per ring of muscle m; ring i's vertices start at first_vertex(m) + i * ring_vertices(m).
  index ring_vertices(index m) const { return specs_[static_cast<std::size_t>(m)].ring_vertices; }
  const ChainLayout& chain(index m) const { return chains_[static_cast<std::size_t>(m)]; }
  /// Muscle m's spec, its sections filled in (from the ellipse or the rest rings).
  const SurfaceSpec<S>& spec(index m) const { return specs_[static_cast<std::size_t>(m)]; }
  index vertex_count() const { return static_cast<index>(x_.size()); }
  /// Vertices of all surfaces.
  Points<const S> vertices() const { return {x_.data(), y_.data(), z_.data(), vertex_count()}; }
  /// Vertices of muscle m are [first_vertex(m), first_vertex(m + 1)).
  index first_vertex(index m) const { return first_vertex_[static_cast<std::size_t>(m)]; }
  /// Outward-facing triangles (vertex indices) of all surfaces; muscle m owns
  /// [first_triangle(m), first_triangle(m + 1)).
  const std::vector<std::array<index, 3>>& triangles() const { return triangles_; }
  index first_triangle(index m) const { return first_triangle_[static_cast<std::size_t>(m)]; }

  /// Volume enclosed by muscle m's surface (divergence theorem) [m^3].
  S volume(index m) const {
    double v = 0;
    const Points<const S> p = vertices();
    for (index t = first_triangle(m); t < first_triangle(m + 1); ++t) {
      const auto& tri = triangles_[static_cast<std::size_t>(t)];
      const Eigen::Vector3d a = p.get(tri[0]).template cast<double>(), b = p.get(tri[1]).template cast<double>(),
                            c = p.get(tri[2]).template cast<double>();
      v += a.dot(b.cross(c)) / 6;
    }
    return S(v);
  }
  S rest_volume(index m) const { return rest_volume_[static_cast<std::size_t>(m)]; }

 private:
  /// Axis tangent at ring i: one-sided at the ends, central inside.
  static vec3 tangent(Points<const S> axis, index f, index n, index i) {
    const index a = i > 0 ? i - 1 : 0, b = i < n ? i + 1 : n;
    return (axis.get(f + b) - axis.get(f + a)).normalized();
  }

  /// Visits the frame (n, b) of each ring i = 0..n of the chain at axis point f: n starts as
  /// `nrm` made normal to the first tangent and is carried along the axis by parallel transport.
  template <class Visit>
  static void walk_frames(Points<const S> axis, index f, index n, vec3 nrm, Visit&& visit) {
    vec3 t = tangent(axis, f, n, 0);
    nrm -= t * t.dot(nrm);
    nrm.normalize();
    for (index i = 0; i <= n; ++i) {
      if (i > 0) {
        const vec3 ti = tangent(axis, f, n, i);
        nrm = kernels::transport(nrm, t, ti);
        t = ti;
      }
      visit(i, nrm, vec3(t.cross(nrm)));
    }
  }

  /// Length each ring covers: half of each neighbouring segment.
  static std::vector<S> ring_lengths(const std::vector<S>& seg) {
    const std::size_t n = seg.size();
    std::vector<S> r(n + 1, S(0));
    for (std::size_t j = 0; j < n; ++j) {
      r[j] += S(0.5) * seg[j];
      r[j + 1] += S(0.5) * seg[j];
    }
    return r;
  }

  void build_triangles() {
    for (index m = 0; m < muscle_count(); ++m) {
      first_triangle_.push_back(static_cast<index>(triangles_.size()));
      const index n = chain(m).segments, K = specs_[static_cast<std::size_t>(m)].ring_vertices;
      const index v0 = first_vertex_[static_cast<std::size_t>(m)];
      auto at = [&](index i, index k) { return v0 + i * K + (k % K); };
      // the sides: two triangles per quad, then the caps as fans around the axis ends
      for (index i = 0; i < n; ++i)
        for (index k = 0; k < K; ++k) {
          triangles_.push_back({at(i, k), at(i, k + 1), at(i + 1, k)});
          triangles_.push_back({at(i, k + 1), at(i + 1, k + 1), at(i + 1, k)});
        }
      const index c0 = v0 + (n + 1) * K, c1 = c0 + 1;
      for (index k = 0; k < K; ++k) {
        triangles_.push_back({c0, at(0, k + 1), at(0, k)});
        triangles_.push_back({c1, at(n, k), at(n, k + 1)});
      }
    }
    first_triangle_.push_back(static_cast<index>(triangles_.size()));
  }

  std::vector<ChainLayout> chains_;
  std::vector<SurfaceSpec<S>> specs_;
  std::vector<index> first_vertex_, first_triangle_;
  std::vector<S> x_, y_, z_;
  std::vector<std::array<index, 3>> triangles_;
  std::vector<std::vector<S>> ring_rest_;
  std::vector<vec3> n0_local_, n0_free_, t0_free_;
  std::vector<S> rest_volume_;
};

}  // namespace sinew
