// SpatialHash: a query finds every stored box that overlaps it.
#include <random>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

#include "../support/rod.hpp"

namespace {

using S = double;
using vec3 = Eigen::Vector3d;
using namespace sinew::test;

}  // namespace

TEST_CASE("SpatialHash: a query finds every box that overlaps it", "[collide]") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<S> u(-1, 1), w(0, 0.1);
  std::vector<vec3> lo, hi;
  for (int b = 0; b < 2000; ++b) {
    const vec3 c(u(rng), u(rng), u(rng)), e(w(rng), w(rng), w(rng));
    lo.push_back(c - e), hi.push_back(c + e);
  }
  sinew::SpatialHash<S> hash;
  hash.build(0.1, lo, hi);
  for (int q = 0; q < 200; ++q) {
    const vec3 c(u(rng), u(rng), u(rng)), e(w(rng), w(rng), w(rng));
    std::vector<int> found(lo.size(), 0);
    hash.query(c - e, c + e, [&](sinew::index b) { ++found[static_cast<std::size_t>(b)]; });
    for (std::size_t b = 0; b < lo.size(); ++b) {
      const bool overlaps = ((c - e).array() <= hi[b].array()).all() && (lo[b].array() <= (c + e).array()).all();
      if (overlaps) CHECK(found[b] == 1);
      CHECK(found[b] <= 1);
    }
  }
  CHECK_THROWS_AS(hash.build(0.0, lo, hi), sinew::InvalidInput);
}
