// sinew's ShapeMatchingSkin against Bullet's soft body (BulletSoftBody 3.24, Debian's
// libbullet-dev) on the same lattice (docs/benchmarks.md, "A peer: Bullet"): an n x n x n box of
// points 1 cm apart, its bottom layer fixed, sagging under gravity. sinew: one ShapeMatchingSkin
// element per cell (k_e = 1000 N/m, damping ratio 0.1), semi-implicit Euler, no collision, with
// the grid kernels a box lattice takes and with the general kernels.
// Bullet: the same nodes and masses, links (kLST = 1, one position iteration) along every lattice
// edge or along the edges of every cell's six tetrahedra (Links), pose matching on (kMT = 0.2;
// Bullet's pose matching is one global shape match of the whole body, not one per element) or
// off, its collisions off. ns per node per step, and each one's largest stable dt found by
// bisection, with the answer each gives at a range of dt and under a sideways load.
//   bench_bullet [--stability]    (--stability: the stable dt and the answers by dt only)
#include <benchmark/benchmark.h>

#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <cstdio>
#include <iterator>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <sinew/sinew.hpp>

#include "../support.hpp"
#include "lattice.hpp"

namespace {

using namespace sinew::bench::peer;

/// Which links Bullet's body has on the lattice: a link along every cell edge (`edges`, 3 a node),
/// or the links that btSoftBodyHelpers::CreateFromTetGenData makes of a tetrahedral mesh (each
/// tetrahedron's six edges, `tetrahedra`), here of every cell's six tetrahedra about its diagonal
/// from corner 0 to corner 6 (Kuhn's split: the 12 edges, one diagonal on each face, the cell's
/// diagonal; 7 links a node). A lattice of edges alone resists no shear but through the one
/// global pose match; the tetrahedra's links hold each cell's shape, as sinew's elements do.
enum class Links { edges, tetrahedra };

/// The largest distance of a point from its rest place [m], position(i) the place of point i of the
/// rest lattice's; infinity where one is not finite (std::max would drop a NaN).
template <class Position>
double largest_displacement(const sinew::SkinSpec<double>& rest, const Position& position) {
  double w = 0;
  for (std::size_t i = 0; i < rest.points.size(); ++i) {
    const double d = (position(sinew::index(i)) - rest.points[i]).norm();
    if (!std::isfinite(d)) return INFINITY;
    w = std::max(w, d);
  }
  return w;
}

/// Bullet's world with one soft body on the same lattice; kMT the pose matching's stiffness, g the
/// gravity [m/s^2].
struct BulletBody {
  btSoftBodyRigidBodyCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btSoftRigidDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  btSoftBody* body = nullptr;

  explicit BulletBody(int n, Links links = Links::edges, double kMT = 0.2, const Eigen::Vector3d& g = {0, 0, -9.81}) {
    const sinew::SkinSpec<double> s = lattice<double>(n);
    const btVector3 gravity(btScalar(g.x()), btScalar(g.y()), btScalar(g.z()));
    world.getWorldInfo().m_gravity = gravity;
    world.setGravity(gravity);
    world.getWorldInfo().m_sparsesdf.Initialize();
    std::vector<btVector3> x;
    std::vector<btScalar> m;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      x.emplace_back(btScalar(s.points[i].x()), btScalar(s.points[i].y()), btScalar(s.points[i].z()));
      m.push_back(btScalar(point_mass));
    }
    body = new btSoftBody(&world.getWorldInfo(), int(x.size()), x.data(), m.data());
    // the corner pairs of a cell's links (corner order of model::box_lattice: (0,0,0) (1,0,0)
    // (1,1,0) (0,1,0), then the same at z = 1): the 12 edges, then the tetrahedra's 6 face
    // diagonals and the cell's diagonal (the tetrahedra {0,1,2,6} {0,1,5,6} {0,3,2,6} {0,3,7,6}
    // {0,4,5,6} {0,4,7,6}: the paths from corner 0 to 6 one axis at a time)
    static constexpr int pairs[19][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5},
                                         {2, 6}, {3, 7}, {0, 2}, {0, 5}, {0, 7}, {1, 6}, {3, 6}, {4, 6}, {0, 6}};
    const int per_cell = links == Links::edges ? 12 : 19;
    std::set<std::pair<sinew::index, sinew::index>> seen;
    for (const auto& e : s.elements)
      for (int l = 0; l < per_cell; ++l) {
        const sinew::index a = e[std::size_t(pairs[l][0])], b = e[std::size_t(pairs[l][1])];
        if (seen.insert({std::min(a, b), std::max(a, b)}).second) body->appendLink(int(a), int(b));
      }
    for (const auto& [bone, i] : s.attached) body->setMass(int(i), 0);
    body->m_cfg.piterations = 1;
    body->m_cfg.kDP = btScalar(0.01);
    body->m_cfg.kMT = btScalar(kMT);
    body->m_cfg.collisions = 0;
    body->setPose(false, true);
    world.addSoftBody(body);
  }
  ~BulletBody() {
    world.removeSoftBody(body);
    delete body;
  }
  void step(double dt) { world.stepSimulation(btScalar(dt), 0, btScalar(dt)); }
  /// Largest distance of a node from its rest position [m], or infinity if not finite.
  double worst(const sinew::SkinSpec<double>& rest) const {
    return largest_displacement(rest, [&](sinew::index i) {
      const btVector3& p = body->m_nodes[int(i)].m_x;
      return Eigen::Vector3d(p.x(), p.y(), p.z());
    });
  }
};

/// The counters of a step on the n x n x n lattice: its nodes, ns per node and step, the dt.
void per_node(benchmark::State& state, int n) {
  const double nodes = double(n) * n * n;
  state.counters["nodes"] = nodes;
  state.counters["ns_per_node"] =
      benchmark::Counter(nodes, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["dt"] = common_dt();
}

/// sinew's scene step, ns per node: the grid kernels (Grid) or the general ones.
template <class S, bool Grid>
void BM_SinewSkin(benchmark::State& state) {
  const int n = int(state.range(0));
  auto scene = sinew_scene<S>(n, common_dt(), Grid);
  for (auto _ : state) scene->step();
  per_node(state, n);
}
BENCHMARK_TEMPLATE(BM_SinewSkin, float, true)->Arg(10)->Arg(20)->Arg(30)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_SinewSkin, double, true)->Arg(10)->Arg(20)->Arg(30)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_SinewSkin, float, false)->Arg(10)->Arg(20)->Arg(30)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_SinewSkin, double, false)->Arg(10)->Arg(20)->Arg(30)->Unit(benchmark::kMicrosecond);

/// The same scene (float, grid kernels) under the OpenMP policy on state.range(1) threads, with
/// the scene's own choice of which passes run in parallel (OpenMP::scene_serial_below_points; the
/// counter "parallel" is 1 where it ran them on more than one thread). Bullet's soft body has no
/// threaded solver: this is what sinew gives on both of this machine's cores, not a like-for-like
/// ratio.
void BM_SinewSkinThreads(benchmark::State& state) {
  const int n = int(state.range(0));
  sinew::OpenMP exec;
  exec.threads = int(state.range(1));
  auto scene = sinew_scene<float>(n, common_dt(), true, exec);
  for (auto _ : state) scene->step();
  per_node(state, n);
  state.counters["parallel"] = scene->execution().threads != 1 ? 1 : 0;
}
BENCHMARK(BM_SinewSkinThreads)->ArgsProduct({{10, 20, 30}, {2}})->UseRealTime()->Unit(benchmark::kMicrosecond);

/// Bullet's step, ns per node, with the links of `links`, with its pose matching (kMT = 0.2) or
/// without (kMT = 0).
template <Links links, bool Pose = true>
void BM_BulletSoftBody(benchmark::State& state) {
  const int n = int(state.range(0));
  BulletBody b(n, links, Pose ? 0.2 : 0.0);
  for (auto _ : state) b.step(common_dt());
  per_node(state, n);
  state.counters["links"] = double(b.body->m_links.size());
}
BENCHMARK_TEMPLATE(BM_BulletSoftBody, Links::edges)->Arg(10)->Arg(20)->Arg(30)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_BulletSoftBody, Links::tetrahedra)->Arg(10)->Arg(20)->Arg(30)->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_BulletSoftBody, Links::tetrahedra, false)
    ->Arg(10)
    ->Arg(20)
    ->Arg(30)
    ->Unit(benchmark::kMicrosecond);

/// The Bullet bodies that --stability compares: links, and the pose matching's stiffness kMT.
struct BulletConfig {
  const char* name;
  Links links;
  double kMT;
};
constexpr BulletConfig bullet_configs[] = {{"edges, pose matching", Links::edges, 0.2},
                                           {"tetrahedra, pose matching", Links::tetrahedra, 0.2},
                                           {"tetrahedra, no pose matching", Links::tetrahedra, 0}};

void stability() {
  const int n = 10;
  const sinew::SkinSpec<double> rest = lattice<double>(n);
  // each engine's largest displacement from the rest place over the second of 2 simulated seconds
  // under gravity g [m] (infinity after a blow-up): a body still moving at 2 s gives its largest
  // excursion, not where its motion happens to be then
  auto run_sag = [](double dt, auto&& step, auto&& worst) {
    const long steps = long(std::ceil(2 / dt)), from = long(std::ceil(1 / dt));
    double w = 0;
    for (long k = 1; k <= steps; ++k) {
      step();
      if (k < from) continue;
      const double d = worst();
      if (!std::isfinite(d)) return double(INFINITY);  // a blow-up (std::max would drop a NaN)
      w = std::max(w, d);
    }
    return w;
  };
  auto sinew_sag = [&](double dt, const Eigen::Vector3d& g = {0, 0, -9.81}) {
    auto scene = sinew_scene<double>(n, dt, true, sinew::Serial{}, g);
    return run_sag(
        dt, [&] { scene->step(); },
        [&] {
          const auto x = scene->template positions<0>();
          return largest_displacement(rest, [&](sinew::index i) { return x.get(i); });
        });
  };
  auto bullet_sag = [&](double dt, const BulletConfig& c, const Eigen::Vector3d& g = {0, 0, -9.81}) {
    BulletBody body(n, c.links, c.kMT, g);
    return run_sag(
        dt, [&] { body.step(dt); }, [&] { return body.worst(rest); });
  };
  // stable: 2 simulated seconds stay finite, every node within 10 cm of its rest place over the
  // second (the box is 9 cm tall; its sag under gravity is a few millimetres); the largest dt
  // (bisection, 2 % wide) at which each runs; steps of 1 s and more are not split
  const double dt = common_dt(),
               s = sinew::bench::largest_true([&](double t) { return sinew_sag(t) <= 0.1; }, 1e-5, 1e-3, 0.02, 1);
  std::printf(
      "10 x 10 x 10 lattice, 2 s under gravity: the largest stable dt, and the largest displacement over the "
      "second second at dt %.3e s and at that dt\n\n",
      dt);
  std::printf("| engine | stable dt [s] | displacement at %.3e s | at the stable dt |\n| --- | ---: | ---: | ---: |\n",
              dt);
  std::printf("| sinew (ShapeMatchingSkin, semi-implicit; suggest_dt %.3e s) | %.3e | %.3g mm | %.3g mm |\n", dt, s,
              1e3 * sinew_sag(dt), 1e3 * sinew_sag(s));
  for (const BulletConfig& c : bullet_configs) {
    const double b = sinew::bench::largest_true([&](double t) { return bullet_sag(t, c) < 0.1; }, 1e-5, 1e-3, 0.02, 1);
    std::printf("| Bullet, %s | %s%.3e | %.3g mm | %.3g mm |\n", c.name, b >= 1 ? "at least " : "", b,
                1e3 * bullet_sag(dt, c), 1e3 * bullet_sag(b, c));
  }
  // what holds each cell's shape: gravity along x (the box loaded in shear, its bottom fixed); a
  // lattice of edges alone has no shear stiffness but its one global pose match
  const Eigen::Vector3d side(9.81, 0, 0);
  std::printf("\nthe same with gravity along x (shear), dt %.3e s: sinew %.3g mm", dt, 1e3 * sinew_sag(dt, side));
  for (const BulletConfig& c : bullet_configs)
    std::printf("; Bullet, %s %.3g mm", c.name, 1e3 * bullet_sag(dt, c, side));
  std::printf("; Bullet, edges, no pose matching %.3g mm\n",
              1e3 * bullet_sag(dt, BulletConfig{"", Links::edges, 0}, side));
  // stable is not the same as right: the answer (that displacement) at each dt against the same
  // engine's answer at dt = 1e-4 s, within 10 % or not. A position projection with one iteration
  // grows softer as its step grows, so it stays bounded where the answer has gone
  const double ref_dt = 1e-4, s_ref = sinew_sag(ref_dt);
  double b_ref[std::size(bullet_configs)];
  std::printf("\nlargest displacement over the second second, against each engine's own at dt = %.0e s (sinew %.3g mm",
              ref_dt, 1e3 * s_ref);
  for (std::size_t i = 0; i < std::size(bullet_configs); ++i) {
    b_ref[i] = bullet_sag(ref_dt, bullet_configs[i]);
    std::printf(", Bullet %s %.3g mm", bullet_configs[i].name, 1e3 * b_ref[i]);
  }
  std::printf("):\n\n| dt [s] | sinew |");
  for (const BulletConfig& c : bullet_configs) std::printf(" Bullet, %s |", c.name);
  std::printf("\n| ---: | ---: |");
  for (std::size_t i = 0; i < std::size(bullet_configs); ++i) std::printf(" ---: |");
  std::printf("\n");
  auto cell = [](double got, double ref) {
    char out[64];
    if (!std::isfinite(got) || got > 1)
      std::snprintf(out, sizeof out, "unstable");
    else
      std::snprintf(out, sizeof out, "%.3g mm (%s)", 1e3 * got,
                    std::abs(got - ref) <= 0.1 * ref ? "within 10 %" : "off");
    return std::string(out);
  };
  for (const double t : {3e-4, 1e-3, dt, 1.5e-3, 1.8e-3, 3e-3, 1e-2, 2e-2, 5e-2}) {
    std::printf("| %.3g | %s |", t, cell(sinew_sag(t), s_ref).c_str());
    for (std::size_t i = 0; i < std::size(bullet_configs); ++i)
      std::printf(" %s |", cell(bullet_sag(t, bullet_configs[i]), b_ref[i]).c_str());
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--stability") {
    stability();
    return 0;
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
