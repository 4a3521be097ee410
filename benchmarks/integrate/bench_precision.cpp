// Work-precision (docs/benchmarks.md, "Work-precision"): for each integrator and a sweep of dt,
// the error against the wall time per simulated second: for the closed forms the largest error
// at t = 1, 2, ..., 10 s, for the scenes the error at their end time.
//  - closed forms: the undamped and the damped spring, the pendulum (large swing; the exact
//    solution by Jacobi's elliptic functions);
//  - without one: a spring muscle chain and the knee scene (with the projection rule, and without
//    a collision rule: "knee_free"), against the same model in double
//    precision with RK4 at a small dt. A reference is accepted only when halving its dt changes it
//    by less than 1 % of the smallest error measured against it; the binary checks and prints
//    this, and records it in the JSON's context.
// Errors (counters): error_position (RMS over the points, or max_t |q - q_exact| for one dof),
// error_angle (the knee angle [rad]), error_volume (the largest muscle volume ratio difference).
// `bench_precision --run NAME` runs one configuration once, without Google Benchmark, for
// callgrind (benchmarks/callgrind_precision.sh counts its instructions).
// `--knee-reference-dt=DT` sets RK4's dt for the knee's reference (1e-5 s),
// `--knee-free-reference-dt=DT` that of the knee without a rule (5e-7 s); `--references-only`
// computes the references, prints their verdicts and stops; `--change-history=knee` (or knee_free)
// runs a reference at its dt and dt/2 side by side and prints their difference every millisecond.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <sinew/sinew.hpp>

#include "../../tests/support/oscillator.hpp"

#include "../support.hpp"

namespace {

using S = double;

// ---------------------------------------------------------------- the pendulum

/// Jacobi's sn(u | m) by the arithmetic-geometric mean (Abramowitz & Stegun 16.4), and the
/// complete elliptic integral K(m) = pi / (2 a_N) from the same means.
struct Jacobi {
  static double K(double m) {
    double a = 1, b = std::sqrt(1 - m);
    while (std::abs(a - b) > 1e-16 * a) {
      const double an = (a + b) / 2;
      b = std::sqrt(a * b), a = an;
    }
    return M_PI / (2 * a);
  }
  static double sn(double u, double m) {
    double a[32], c[32];
    a[0] = 1;
    double b = std::sqrt(1 - m);
    c[0] = std::sqrt(m);
    int n = 0;
    while (std::abs(c[n]) > 1e-16 && n < 30) {
      a[n + 1] = (a[n] + b) / 2;
      c[n + 1] = (a[n] - b) / 2;
      b = std::sqrt(a[n] * b);
      ++n;
    }
    double phi = std::ldexp(a[n] * u, n);
    for (int k = n; k > 0; --k) phi = (phi + std::asin(c[k] / a[k] * std::sin(phi))) / 2;
    return std::sin(phi);
  }
};

/// theta'' = -(g/L) sin theta, released from rest at theta0: theta(t) = 2 asin(k sn(K - w t | k^2)),
/// k = sin(theta0 / 2), w = sqrt(g / L) (e.g. Lawden, "Elliptic Functions and Applications", 1989,
/// Sec. 5.2). A System in the sense of the Integrator concept.
class Pendulum {
 public:
  using scalar = S;
  Pendulum(S w, S theta0) : w_(w), theta0_(theta0), q_{theta0}, v_{0} {}
  sinew::StateView<S> state() { return {q_, v_, 1}; }
  void constrain(sinew::StateView<S>) {}
  void accelerations(S, sinew::ConstStateView<S> s, S* a) const { a[0] = -w_ * w_ * std::sin(s.q[0]); }
  double exact_q(double t) const {
    const double k = std::sin(theta0_ / 2), m = k * k;
    return 2 * std::asin(k * Jacobi::sn(Jacobi::K(m) - w_ * t, m));
  }

 private:
  S w_, theta0_, q_[1], v_[1];
};

/// Steps a one-dof system to T with dt; returns the largest |q - q_exact| at t = 1, 2, ... T s.
template <class I, class System>
S integrate(System& sys, S T, S dt) {
  sinew::bench::Scratch<I> ws(1);
  const auto n = static_cast<long>(std::llround(T / dt)), every = static_cast<long>(std::llround(1 / dt));
  S worst = 0;
  for (long s = 0; s < n; ++s) {
    I{}.step(sys, sinew::Serial{}, S(s) * dt, dt, ws.view());
    if ((s + 1) % every == 0) worst = std::max(worst, std::abs(sys.state().q[0] - sys.exact_q(double(s + 1) * dt)));
  }
  return worst;
}

// ---------------------------------------------------------------- the chain and the knee

/// What a scene run reports at its end.
struct Snapshot {
  std::vector<S> points;  // every tissue point, x y z
  S angle = 0;
  std::vector<S> volumes;  // muscle volume ratios
  bool ok = true;
};

sinew::SpringMuscle<S> chain_muscle() {
  sinew::MuscleSpec<S> m;
  m.name = "chain";
  m.origin = {0, {0, 0, 0}};
  m.insertion = {0, {0, 0, -0.3}};
  m.segments = 8;
  m.mass = 0.1;
  m.stiffness = 2000;
  m.max_force = 400;
  m.damping = sinew::model::spring_damping<S>(2000, 0.1, 8, 0.2);
  return sinew::SpringMuscle<S>({m});
}

template <class Scene>
Snapshot snapshot(const Scene& scene) {
  Snapshot s;
  scene.visit_tissues([&](const auto& t, sinew::Points<const S> x, sinew::Points<const S>) {
    for (sinew::index i = 0; i < x.size; ++i) s.points.insert(s.points.end(), {x.x[i], x.y[i], x.z[i]});
    if constexpr (std::is_same_v<std::decay_t<decltype(t)>, sinew::SpringMuscle<S>>)
      if (const auto* surf = t.surface())
        for (sinew::index m = 0; m < surf->muscle_count(); ++m)
          s.volumes.push_back(surf->volume(m) / surf->rest_volume(m));
  });
  return s;
}

/// The chain, pulled by its activation from rest, to T.
template <class I>
Snapshot run_chain(S T, S dt) {
  sinew::Skeleton<S> sk(sinew::BoneSpec<S>{"ground"});
  sinew::SceneOptions<S> o;
  o.dt = dt;
  o.check_interval = std::numeric_limits<sinew::index>::max();  // no check within the timed steps
  sinew::Scene<I, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>> scene(sk, o, chain_muscle());
  scene.template tissue<0>().set_activation(0, 0.5);
  // start from a sagging chain: every inner point 1 cm sideways, so that it swings as it pulls
  scene.visit_tissues([](auto&, sinew::Points<S> x, sinew::Points<S>) {
    for (sinew::index i = 1; i + 1 < x.size; ++i) x.x[i] += 0.01 * std::sin(M_PI * double(i) / double(x.size - 1));
  });
  scene.reset_energy_reference();
  scene.advance(T);
  return snapshot(scene);
}

const sinew::model::KneeModel<S>& knee_model() {
  static const sinew::model::KneeModel<S> m = sinew::model::knee_model_from_slices<S>(sinew::model::leg_phantom());
  return m;
}

/// The knee scene of the example's model at dt, with the projection rule (problem "knee") or
/// without a collision rule (Rule = NoCollision, problem "knee_free").
template <class I, class Rule>
using KneeScene = sinew::Scene<I, Rule, sinew::Serial, sinew::SpringMuscle<S>, sinew::ShapeMatchingSkin<S>>;
template <class I, class Rule>
KneeScene<I, Rule> knee_scene(S dt) {
  const auto& model = knee_model();
  sinew::SceneOptions<S> o;
  o.dt = dt;
  o.check_interval = 10;
  return KneeScene<I, Rule>(model.skeleton, o, model.muscles, model.fat);
}

/// One step of the knee flexion (the example's activation ramp).
template <class Scene>
void flexion_step(Scene& scene) {
  for (sinew::index f : {0, 1})
    scene.template tissue<0>().set_activation(f, sinew::model::flexor_activation(scene.time(), S(0.85)));
  scene.step();
}

/// The knee flexion to T.
template <class I, class Rule = sinew::ClosestPointProjection>
Snapshot run_knee(S T, S dt) {
  auto scene = knee_scene<I, Rule>(dt);
  Snapshot s;
  try {
    const auto n = static_cast<long>(std::llround(T / dt));
    for (long k = 0; k < n; ++k) flexion_step(scene);
  } catch (const sinew::Unstable&) {
    s.ok = false;
    return s;
  }
  s = snapshot(scene);
  s.angle = scene.joint_angle(scene.skeleton().joint_index(sinew::model::LegNames::knee));
  return s;
}

/// --change-history: the knee's RK4 runs at dt and dt/2 side by side to T; every millisecond the
/// RMS change between them and the point that changed most. Shows when and where a reference's
/// halving moves it (docs/benchmarks.md, "Work-precision").
template <class Rule>
void change_history(S dt, S T) {
  auto a = knee_scene<sinew::RK4, Rule>(dt);
  auto b = knee_scene<sinew::RK4, Rule>(dt / 2);
  const auto per_ms = static_cast<long>(std::llround(1e-3 / dt));
  const auto n = static_cast<long>(std::llround(T / dt));
  std::printf("t [s]  RMS change [m]  largest [m]  at point\n");
  for (long k = 1; k <= n; ++k) {
    flexion_step(a);
    flexion_step(b), flexion_step(b);
    if (k % per_ms != 0) continue;
    const Snapshot sa = snapshot(a), sb = snapshot(b);
    S sum = 0, worst = 0;
    std::size_t at = 0;
    for (std::size_t p = 0; p < sa.points.size() / 3; ++p) {
      S e = 0;
      for (std::size_t c = 0; c < 3; ++c)
        e += (sa.points[3 * p + c] - sb.points[3 * p + c]) * (sa.points[3 * p + c] - sb.points[3 * p + c]);
      sum += e;
      if (e > worst) worst = e, at = p;
    }
    std::printf("%.3f  %.3e  %.3e  %zu\n", double(k) * dt, std::sqrt(sum / S(sa.points.size() / 3)), std::sqrt(worst),
                at);
  }
}

struct Errors {
  S position = 0, angle = 0, volume = 0;
};

/// The differences of `a` from the reference `b`; none where there is no reference (--run).
Errors compare(const Snapshot& a, const Snapshot& b) {
  Errors e;
  if (b.points.size() != a.points.size()) return e;
  for (std::size_t i = 0; i < a.points.size(); ++i)
    e.position += (a.points[i] - b.points[i]) * (a.points[i] - b.points[i]);
  e.position = std::sqrt(e.position / S(a.points.size() / 3));
  e.angle = std::abs(a.angle - b.angle);
  for (std::size_t i = 0; i < a.volumes.size(); ++i)
    e.volume = std::max(e.volume, std::abs(a.volumes[i] - b.volumes[i]));
  return e;
}

// ---------------------------------------------------------------- the sweep

struct Config {
  std::string name, problem, integrator;
  S dt, T;
  std::function<Errors()> run;  // one run to T: its errors
};

std::vector<Config>& configs() {
  static std::vector<Config> c;
  return c;
}

struct Reference {
  Snapshot at, half;
  S dt = 0, change = 0;
};
std::map<std::string, Reference>& references() {
  static std::map<std::string, Reference> r;
  return r;
}

/// The knee flexion with integrator I and collision rule Rule over its dt sweep, against the
/// reference of `problem`.
template <class I, class Rule>
void add_knee(const char* iname, const char* problem) {
  for (const S dt : {6e-4, 4e-4, 2e-4, 1e-4, 5e-5})
    configs().push_back(
        {std::string(problem) + "/" + iname + "/dt:" + std::to_string(dt), problem, iname, dt, 0.5, [=] {
           const Snapshot s = run_knee<I, Rule>(0.5, dt);
           if (!s.ok) return Errors{NAN, NAN, NAN};
           return compare(s, references().at(problem).at);
         }});
}

template <class I>
void add_integrator(const char* iname) {
  const S w = 10;
  for (const S dt : {0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001}) {
    const S T = 10;
    for (const S zeta : {0.0, 0.1}) {
      const std::string p = zeta == 0 ? "spring" : "damped_spring";
      configs().push_back({p + "/" + iname + "/dt:" + std::to_string(dt), p, iname, dt, T, [=] {
                             sinew::test::Oscillator<S> osc(w, zeta, 1, 0);
                             return Errors{integrate<I>(osc, T, dt), 0, 0};
                           }});
    }
    configs().push_back({std::string("pendulum/") + iname + "/dt:" + std::to_string(dt), "pendulum", iname, dt, T, [=] {
                           Pendulum p(std::sqrt(9.81), 2.0);
                           return Errors{integrate<I>(p, T, dt), 0, 0};
                         }});
  }
  for (const S dt : {2e-4, 1e-4, 5e-5, 2.5e-5, 1.25e-5})
    configs().push_back({std::string("chain/") + iname + "/dt:" + std::to_string(dt), "chain", iname, dt, 0.2,
                         [=] { return compare(run_chain<I>(0.2, dt), references().at("chain").at); }});
  add_knee<I, sinew::ClosestPointProjection>(iname, "knee");
  add_knee<I, sinew::NoCollision>(iname, "knee_free");
}

/// Problems measured against a reference run rather than a closed form.
bool against_reference(const std::string& problem) {
  return problem == "chain" || problem == "knee" || problem == "knee_free";
}

/// RK4's dt for the knee's reference (--knee-reference-dt=); 1e-5 s by default (docs/benchmarks.md).
S knee_reference_dt = 1e-5;
/// The same for the knee without a collision rule (--knee-free-reference-dt=); 5e-7 s by default:
/// the scene converges at first order, and at 1e-6 s the change (9.4e-8 m) was just above 1 % of its
/// smallest error (9.2e-6 m).
S knee_free_reference_dt = 5e-7;

void make_references() {
  Reference& c = references()["chain"];
  c.dt = 1e-6;
  c.at = run_chain<sinew::RK4>(0.2, c.dt);
  c.half = run_chain<sinew::RK4>(0.2, c.dt / 2);
  c.change = compare(c.half, c.at).position;
  Reference& k = references()["knee"];
  k.dt = knee_reference_dt;
  k.at = run_knee<sinew::RK4>(0.5, k.dt);
  k.half = run_knee<sinew::RK4>(0.5, k.dt / 2);
  k.change = compare(k.half, k.at).position;
  Reference& f = references()["knee_free"];
  f.dt = knee_free_reference_dt;
  f.at = run_knee<sinew::RK4, sinew::NoCollision>(0.5, f.dt);
  f.half = run_knee<sinew::RK4, sinew::NoCollision>(0.5, f.dt / 2);
  f.change = compare(f.half, f.at).position;
}

__attribute__((noinline)) Errors run_config(const Config& c) { return c.run(); }

}  // namespace

int main(int argc, char** argv) {
  // this binary's own options, taken out before Google Benchmark reads the rest
  bool references_only = false;
  std::string history;  // "knee" or "knee_free": print the reference's change over time and stop
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--knee-reference-dt=", 0) == 0)
      knee_reference_dt = std::stod(a.substr(20));
    else if (a.rfind("--knee-free-reference-dt=", 0) == 0)
      knee_free_reference_dt = std::stod(a.substr(25));
    else if (a == "--references-only")
      references_only = true;
    else if (a.rfind("--change-history=", 0) == 0)
      history = a.substr(17);
    else
      argv[kept++] = argv[i];
  }
  argc = kept;
  if (history == "knee" || history == "knee_free") {
    if (history == "knee")
      change_history<sinew::ClosestPointProjection>(knee_reference_dt, 0.5);
    else
      change_history<sinew::NoCollision>(knee_free_reference_dt, 0.5);
    return 0;
  }
  if (!history.empty()) {
    std::fprintf(stderr, "bench_precision: --change-history= takes knee or knee_free, not '%s'\n", history.c_str());
    return 2;
  }
  add_integrator<sinew::SemiImplicitEuler>("semi-implicit");
  add_integrator<sinew::ExplicitEuler>("explicit-euler");
  add_integrator<sinew::VelocityVerlet>("verlet");
  add_integrator<sinew::RK4>("rk4");
  if (argc == 3 && std::string(argv[1]) == "--run") {  // one configuration, for callgrind
    for (const Config& c : configs())
      if (c.name == argv[2]) {
        // empty: the run is counted, not compared
        references()["chain"], references()["knee"], references()["knee_free"];
        // the knee's model is built once per process: before the counted run, not inside it
        if (c.problem.rfind("knee", 0) == 0) knee_model();
        const Errors e = run_config(c);
        if (against_reference(c.problem))
          std::printf("%s: ran (no reference in --run mode)\n", c.name.c_str());
        else
          std::printf("%s: error_position %.6e\n", c.name.c_str(), e.position);
        return 0;
      }
    std::fprintf(stderr, "bench_precision: no configuration '%s'\n", argv[2]);
    return 2;
  }
  if (argc == 2 && std::string(argv[1]) == "--list") {
    for (const Config& c : configs()) std::printf("%s\n", c.name.c_str());
    return 0;
  }
  std::fprintf(stderr, "bench_precision: references (RK4, double)...\n");
  make_references();
  // the smallest error measured against each reference, from one untimed pass
  std::map<std::string, S> smallest;
  for (const Config& c : configs())
    if (against_reference(c.problem)) {
      const Errors e = c.run();
      if (std::isfinite(e.position) && e.position > 0) {
        auto [it, fresh] = smallest.emplace(c.problem, e.position);
        if (!fresh) it->second = std::min(it->second, e.position);
      }
    }
  for (auto& [p, r] : references()) {
    const bool ok = r.change < 0.01 * smallest[p];
    char text[256];
    std::snprintf(text, sizeof text,
                  "RK4 at dt %.3g s; halving dt moves it by %.3e m (RMS), %s 1%% of the smallest error %.3e m", r.dt,
                  r.change, ok ? "below" : "NOT below", smallest[p]);
    std::fprintf(stderr, "reference %s: %s: %s\n", p.c_str(), text, ok ? "accepted" : "REJECTED");
    benchmark::AddCustomContext("reference_" + p, std::string(ok ? "accepted: " : "rejected: ") + text);
  }
  if (references_only) return 0;
  for (const Config& c : configs())
    benchmark::RegisterBenchmark(("BM_WorkPrecision/" + c.name).c_str(), [c](benchmark::State& st) {
      Errors e;
      for (auto _ : st) {
        e = run_config(c);
        benchmark::DoNotOptimize(e);
      }
      if (!std::isfinite(e.position)) {
        st.SkipWithError("unstable at this dt");
        return;
      }
      st.counters["error_position"] = e.position;
      st.counters["error_angle"] = e.angle;
      st.counters["error_volume"] = e.volume;
      st.counters["dt"] = c.dt;
      st.counters["T"] = c.T;
    })->Unit(benchmark::kMicrosecond);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
