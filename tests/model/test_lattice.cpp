// Lattices of a material: each element's constants follow from a modulus and its size (docs/model.md,
// "The fat as a material"), so that a lattice refined keeps its response: a column sagging under its
// own weight takes the closed form at every resolution, and a cantilever's deflection converges.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

namespace {

using S = double;
using vec3 = Eigen::Vector3d;

/// The sag of the top face of a cube of side H, n cells a side, of material m, its bottom face
/// fixed, after T seconds under gravity (semi-implicit Euler at suggest_dt): the mean fall of the
/// top face's points [m].
S column_sag(int n, const sinew::model::SkinMaterial<S>& m, S H, S T) {
  sinew::SkinSpec<S> spec = sinew::model::box_lattice<S>(n + 1, n + 1, n + 1, H / n, m);
  spec.iterations = 3;
  for (sinew::index i = 0; i < sinew::index(spec.points.size()); ++i)
    if (spec.points[std::size_t(i)].z() == 0) spec.attached.push_back({0, i});
  using Scene = sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::ShapeMatchingSkin<S>>;
  sinew::SceneOptions<S> o;
  const Scene probe(sinew::Skeleton<S>{}, o, sinew::ShapeMatchingSkin<S>(spec));
  o.dt = sinew::suggest_dt(probe);
  o.check_interval = 100;
  Scene scene(sinew::Skeleton<S>{}, o, sinew::ShapeMatchingSkin<S>(spec));
  scene.advance(T);
  const sinew::Points<const S> x = scene.positions<0>();
  S sag = 0;
  int top = 0;
  for (sinew::index i = 0; i < x.size; ++i)
    if (spec.points[std::size_t(i)].z() > H * (1 - 1e-9)) sag += H - x.get(i).z(), ++top;
  return sag / top;
}

}  // namespace

TEST_CASE("apply_material: the material form's modulus, masses from the density, dampers from k_h", "[model]") {
  const S E = 2.0e4, h = 0.01;
  const sinew::model::SkinMaterial<S> m{E, 1000, 0.25};
  SECTION("a lone cube: A_qq = 8 (h/2)^2 I = 2 h^2 I, so k_h = E h^3 / (2 h^2) = E h / 2") {
    const sinew::SkinSpec<S> s = sinew::model::box_lattice<S>(2, 2, 2, h, m);
    REQUIRE(s.modulus.size() == 1);
    CHECK(s.modulus[0] == E);
    CHECK(s.stiffness.empty());
    // masses: the cube's rho h^3, an eighth to each corner; the damper 2 zeta sqrt(k_h m)
    for (const S p : s.mass) CHECK(p == Approx(1000 * h * h * h / 8).epsilon(1e-12));
    CHECK(s.damping[0] == Approx(2 * 0.25 * std::sqrt(E * h / 2 * 1000 * h * h * h / 8)).epsilon(1e-12));
    const sinew::ShapeMatchingSkin<S> skin(s);
    CHECK(skin.material());
    CHECK(skin.spec().stiffness[0] == Approx(E * h / 2).epsilon(1e-12));
  }
  SECTION("the paper's equivalent k_e = 3 E V / sum of shares times squared corner offsets") {
    // a cube of 2 x 2 x 2 cells: each cell has a lattice corner (share 1), three edge points
    // (1/2), three face centres (1/4) and the centre (1/8)
    const sinew::SkinSpec<S> s = sinew::model::box_lattice<S>(3, 3, 3, h, m);
    const std::vector<S> share = sinew::model::point_shares(s);
    const S moment = 3 * h * h / 4 * (1 + 3.0 / 2 + 3.0 / 4 + 1.0 / 8);
    for (sinew::index e = 0; e < 8; ++e)
      CHECK(sinew::model::element_stiffness(s, e, E, share) == Approx(3 * E * h * h * h / moment).epsilon(1e-12));
  }
  SECTION("k_h scales with the element's size, the masses with its volume") {
    const sinew::ShapeMatchingSkin<S> a(sinew::model::box_lattice<S>(2, 2, 2, h, m));
    const sinew::ShapeMatchingSkin<S> b(sinew::model::box_lattice<S>(2, 2, 2, h / 2, m));
    CHECK(b.spec().stiffness[0] == Approx(a.spec().stiffness[0] / 2).epsilon(1e-12));
    CHECK(b.spec().mass[0] == Approx(a.spec().mass[0] / 8).epsilon(1e-12));
  }
  SECTION("bad materials are refused") {
    sinew::SkinSpec<S> s = sinew::model::box_lattice<S>(2, 2, 2, h, m);
    CHECK_THROWS_AS(sinew::model::apply_material(s, sinew::model::SkinMaterial<S>{0, 1000, 0.3}), sinew::InvalidInput);
    CHECK_THROWS_AS(sinew::model::apply_material(s, sinew::model::SkinMaterial<S>{1e4, 1000, -1}), sinew::InvalidInput);
    CHECK_THROWS_AS(sinew::model::apply_material(s, sinew::model::SkinMaterial<S>{1e4, 1000, 0.3},
                                                 [](sinew::index) { return std::nan(""); }),
                    sinew::InvalidInput);
  }
}

TEST_CASE("apply_material: a column's sag is the closed form at every resolution", "[model]") {
  // a cube of 4 cm of 10 kPa at 900 kg/m^3, its foot fixed: a uniaxial column of Poisson ratio 0
  // sags rho g H^2 / (2 E) = 0.706 mm at its top. Its displacement is quadratic in the height;
  // the lattice's points along the height take it exactly (as linear elements do in one
  // dimension), so that 2, 4 and 8 cells a side agree with the closed form
  const sinew::model::SkinMaterial<S> m{1e4, 900, 0.3};
  const S H = 0.04, closed = 900 * 9.81 * H * H / (2 * 1e4);
  for (const int n : {2, 4, 8}) {
    INFO(n << " cells a side");
    CHECK(column_sag(n, m, H, 2.0) == Approx(closed).epsilon(0.01));
  }
}

TEST_CASE("apply_material: a cantilever's deflection converges under refinement", "[model]") {
  // a beam 1 x 1 x 4 cm of 100 kPa at 900 kg/m^3 along x, its end x = 0 fixed, sagging under
  // gravity: Euler-Bernoulli gives the tip w = q L^4 / (8 E I) = 12 rho g L^4 / (8 E h^2)
  // = 3.39 mm. A lattice of hexahedra is too stiff in bending when coarse (shear locking), so the
  // tip's deflection grows as the lattice is refined, each change less than the last, towards it.
  const sinew::model::SkinMaterial<S> m{1e5, 900, 0.3};
  const S h = 0.01, L = 0.04, beam = 12 * 900 * 9.81 * L * L * L * L / (8 * 1e5 * h * h);
  std::vector<S> tip;
  for (const int n : {1, 2, 4}) {
    sinew::SkinSpec<S> spec = sinew::model::box_lattice<S>(4 * n + 1, n + 1, n + 1, h / n, m);
    spec.iterations = 3;
    for (sinew::index i = 0; i < sinew::index(spec.points.size()); ++i)
      if (spec.points[std::size_t(i)].x() == 0) spec.attached.push_back({0, i});
    using Scene =
        sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::ShapeMatchingSkin<S>>;
    sinew::SceneOptions<S> o;
    const Scene probe(sinew::Skeleton<S>{}, o, sinew::ShapeMatchingSkin<S>(spec));
    o.dt = sinew::suggest_dt(probe);
    o.check_interval = 100;
    Scene scene(sinew::Skeleton<S>{}, o, sinew::ShapeMatchingSkin<S>(spec));
    scene.advance(1.0);  // settled: its dampers have taken out the start's swing
    const sinew::Points<const S> x = scene.positions<0>();
    S w = 0;
    int at_tip = 0;
    for (sinew::index i = 0; i < x.size; ++i)
      if (spec.points[std::size_t(i)].x() > L * (1 - 1e-9))
        w += spec.points[std::size_t(i)].z() - x.get(i).z(), ++at_tip;
    tip.push_back(w / at_tip);
  }
  INFO("tips " << tip[0] << " " << tip[1] << " " << tip[2] << " m, Euler-Bernoulli " << beam);
  CHECK(tip[0] < tip[1]);
  CHECK(tip[1] < tip[2]);
  CHECK(tip[2] - tip[1] < tip[1] - tip[0]);
  CHECK(tip[2] < 1.05 * beam);
  CHECK(tip[2] > 0.5 * beam);
}
