// sinew's ShapeMatchingSkin against Bullet's soft body (BulletSoftBody 3.24, Debian's
// libbullet-dev) on the same lattice (docs/benchmarks.md, "A peer: Bullet"): an n x n x n box of
// points 1 cm apart, its bottom layer fixed, sagging under gravity. sinew: one ShapeMatchingSkin
// element per cell (k_e = 1000 N/m, damping ratio 0.1), semi-implicit Euler, no collision, with
// the grid kernels a box lattice takes and with the general kernels.
// Bullet: the same nodes and masses, a link along every lattice edge (kLST = 1, one position
// iteration), pose matching on (kMT = 0.2; Bullet's pose matching is one global shape match of
// the whole body, not one per element), its collisions off. ns per node per step, and each
// one's largest stable dt found by bisection, with the answer each gives at a range of dt.
//   bench_bullet [--stability]    (--stability: the stable dt and the answers by dt only)
#include <benchmark/benchmark.h>

#include <BulletSoftBody/btSoftBody.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <cstdio>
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

/// Bullet's world with one soft body on the same lattice.
struct BulletBody {
  btSoftBodyRigidBodyCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btSoftRigidDynamicsWorld world{&dispatcher, &broadphase, &solver, &config};
  btSoftBody* body = nullptr;

  explicit BulletBody(int n) {
    const sinew::SkinSpec<double> s = lattice<double>(n);
    world.getWorldInfo().m_gravity = btVector3(0, 0, btScalar(-9.81));
    world.setGravity(btVector3(0, 0, btScalar(-9.81)));
    world.getWorldInfo().m_sparsesdf.Initialize();
    std::vector<btVector3> x;
    std::vector<btScalar> m;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      x.emplace_back(btScalar(s.points[i].x()), btScalar(s.points[i].y()), btScalar(s.points[i].z()));
      m.push_back(btScalar(point_mass));
    }
    body = new btSoftBody(&world.getWorldInfo(), int(x.size()), x.data(), m.data());
    std::set<std::pair<sinew::index, sinew::index>> edges;
    static constexpr int pairs[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6},
                                         {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (const auto& e : s.elements)
      for (const auto& p : pairs) {
        const sinew::index a = e[std::size_t(p[0])], b = e[std::size_t(p[1])];
        if (edges.insert({std::min(a, b), std::max(a, b)}).second) body->appendLink(int(a), int(b));
      }
    for (const auto& [bone, i] : s.attached) body->setMass(int(i), 0);
    body->m_cfg.piterations = 1;
    body->m_cfg.kDP = btScalar(0.01);
    body->m_cfg.kMT = btScalar(0.2);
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
    double w = 0;
    for (int i = 0; i < body->m_nodes.size(); ++i) {
      const btVector3& p = body->m_nodes[i].m_x;
      const double d = std::sqrt(std::pow(p.x() - rest.points[std::size_t(i)].x(), 2) +
                                 std::pow(p.y() - rest.points[std::size_t(i)].y(), 2) +
                                 std::pow(p.z() - rest.points[std::size_t(i)].z(), 2));
      if (!std::isfinite(d)) return INFINITY;
      w = std::max(w, d);
    }
    return w;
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
/// the scene's own choice of which passes run in parallel (OpenMP::scene_serial_below_ns; the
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

void BM_BulletSoftBody(benchmark::State& state) {
  const int n = int(state.range(0));
  BulletBody b(n);
  for (auto _ : state) b.step(common_dt());
  per_node(state, n);
}
BENCHMARK(BM_BulletSoftBody)->Arg(10)->Arg(20)->Arg(30)->Unit(benchmark::kMicrosecond);

void stability() {
  const int n = 10;
  const sinew::SkinSpec<double> rest = lattice<double>(n);
  // each engine's largest displacement from the rest place after 2 simulated seconds [m]
  // (infinity after a blow-up)
  auto sinew_sag = [&](double dt) {
    auto scene = sinew_scene<double>(n, dt);
    for (long k = 0; k < long(std::ceil(2 / dt)); ++k) scene->step();
    const auto x = scene->template positions<0>();
    double w = 0;
    for (sinew::index i = 0; i < x.size; ++i) {
      const double d = (x.get(i) - rest.points[std::size_t(i)]).norm();
      if (!std::isfinite(d)) return double(INFINITY);  // a blow-up (std::max would drop a NaN)
      w = std::max(w, d);
    }
    return w;
  };
  auto bullet_sag = [&](double dt) {
    BulletBody body(n);
    for (long k = 0; k < long(std::ceil(2 / dt)); ++k) body.step(dt);
    return body.worst(rest);
  };
  // stable: 2 simulated seconds stay finite, every node within 10 cm of its rest place (the box is
  // 9 cm tall; its sag under gravity is a few millimetres)
  auto sinew_runs = [&](double dt) { return sinew_sag(dt) <= 0.1; };
  auto bullet_runs = [&](double dt) { return bullet_sag(dt) < 0.1; };
  // the largest dt (bisection, 2 % wide) at which each runs; steps of 1 s and more are not split
  const double s = sinew::bench::largest_true(sinew_runs, 1e-5, 1e-3, 0.02, 1),
               b = sinew::bench::largest_true(bullet_runs, 1e-5, 1e-3, 0.02, 1);
  std::printf(
      "stable dt, 10 x 10 x 10 lattice, 2 s under gravity: sinew (ShapeMatchingSkin, semi-implicit) %.3e s "
      "(suggest_dt %.3e s); Bullet soft body %s%.3e s\n",
      s, common_dt(), b >= 1 ? "at least " : "", b);
  // how far the top sags after 2 s: at the common dt, and Bullet at its own largest step
  std::printf(
      "largest displacement after 2 s: sinew %.2f mm at dt %.3e s; Bullet %.2f mm at dt %.3e s, %.2f mm at "
      "dt %.3e s\n",
      1e3 * sinew_sag(common_dt()), common_dt(), 1e3 * bullet_sag(common_dt()), common_dt(), 1e3 * bullet_sag(b), b);
  // stable is not the same as right: the answer (that displacement) at each dt against the same
  // engine's answer at dt = 1e-4 s, within 10 % or not. A position projection with one iteration
  // grows softer as its step grows, so it stays bounded where the answer has gone
  const double ref_dt = 1e-4, s_ref = sinew_sag(ref_dt), b_ref = bullet_sag(ref_dt);
  auto cell = [](double got, double ref) {
    char out[64];
    if (!std::isfinite(got) || got > 1)
      std::snprintf(out, sizeof out, "unstable");
    else
      std::snprintf(out, sizeof out, "%.3g mm (%s)", 1e3 * got,
                    std::abs(got - ref) <= 0.1 * ref ? "within 10 %" : "off");
    return std::string(out);
  };
  std::printf(
      "\nlargest displacement after 2 s, against each engine's own at dt = %.0e s (sinew %.3g mm, Bullet %.3g mm):\n\n",
      ref_dt, 1e3 * s_ref, 1e3 * b_ref);
  std::printf("| dt [s] | sinew | Bullet |\n| ---: | ---: | ---: |\n");
  for (const double dt : {3e-4, 1e-3, common_dt(), 1.5e-3, 1.8e-3, 3e-3, 1e-2, 2e-2, 5e-2})
    std::printf("| %.3g | %s | %s |\n", dt, cell(sinew_sag(dt), s_ref).c_str(), cell(bullet_sag(dt), b_ref).c_str());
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
