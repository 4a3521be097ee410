// Contraction models and activation dynamics against their closed forms: a muscle held at a
// length reproduces the force-length curve, one lengthened and shortened at constant speed the
// force-velocity curve, an excitation step the activation's time course; the curves are
// continuous where they are clamped and at v = 0; and the new parameters are checked.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/sinew.hpp>

#include "../support/chain.hpp"

namespace {

using S = double;
using Hill = sinew::SpringMuscle<S, sinew::HillContraction<>>;

/// A muscle tissue's points, bound to a skeleton of the world alone and at its initial state.
struct Started {
  std::vector<S> x, v;
  sinew::index n;
  sinew::Points<S> px() { return {x.data(), x.data() + n, x.data() + 2 * n, n}; }
  sinew::Points<S> pv() { return {v.data(), v.data() + n, v.data() + 2 * n, n}; }
};
template <class Muscles>
Started start(Muscles& muscles) {
  const sinew::Skeleton<S> world;
  muscles.bind(world);
  const sinew::index n = muscles.point_count();
  Started s{std::vector<S>(std::size_t(3 * n)), std::vector<S>(std::size_t(3 * n)), n};
  const auto poses = world.initial_poses();
  muscles.initial_state(poses.data(), s.px(), s.pv());
  return s;
}

// De Groote et al. (2016), restated from the paper's supplement for the check
S fl(S l) {
  const S b[3][4] = {{0.815, 1.055, 0.162, 0.063}, {0.433, 0.717, -0.030, 0.200}, {0.100, 1.000, 0.354, 0.0}};
  S f = 0;
  for (const auto& t : b) f += t[0] * std::exp(-0.5 * std::pow((l - t[1]) / (t[2] + t[3] * l), 2));
  return f;
}
S fv(S v) { return std::max(-0.318 * std::asinh(-8.149 * v - 0.374) + 0.886, 0.0); }
S fpe(S l) { return std::max((std::exp(4 * (l - 1) / 0.6) - 1) / (std::exp(4.0) - 1), 0.0); }

constexpr S f_max = 1000, l_o = 0.1, l_ts = 0.2, alpha_o = 0.3, v_max = 10;

/// One muscle of one segment from the world origin down to z = -length, its insertion free
/// and moving at `rate` along the axis; the tension the Hill model sets for it at activation a.
S hill_tension(S length, S rate, S a) {
  auto m = sinew::test::hanging_chain<S>(1, 1e4, 0.05, 0.05, length, l_ts + l_o * std::cos(alpha_o), 0.0);
  m.max_force = f_max;
  m.fibre = {l_o, l_ts, alpha_o, v_max};
  Hill muscle({m});
  Started st = start(muscle);
  st.v[5] = -rate;  // the insertion's z velocity: lengthening at `rate`
  muscle.set_activation(0, a);
  muscle.update_tension(st.px(), st.pv(), 1e-4);
  return muscle.contraction_tension(0);
}

/// The closed form: rigid tendon, constant fibre height l_o sin(alpha_o).
S expected(S length, S rate, S a) {
  const S along = length - l_ts, h = l_o * std::sin(alpha_o), l = std::hypot(along, h), c = along / l;
  const S vn = rate * c / (v_max * l_o);
  return f_max * (a * fl(l / l_o) * fv(vn) + fpe(l / l_o)) * c;
}

}  // namespace

TEST_CASE("HillContraction: a muscle held at each length gives the force-length curves", "[tissue][contraction]") {
  for (S lt = 0.5; lt <= 1.6 + 1e-9; lt += 0.05) {
    // the muscle-tendon length whose fibre has the normalised length lt
    const S h = l_o * std::sin(alpha_o), length = l_ts + std::sqrt(std::pow(lt * l_o, 2) - h * h);
    CHECK(hill_tension(length, 0, 1) == Approx(expected(length, 0, 1)).epsilon(1e-12));
    CHECK(hill_tension(length, 0, 0) == Approx(expected(length, 0, 0)).epsilon(1e-12).margin(1e-9));
  }
  // at the optimal length and no speed: F_max f_L(1) f_V(0) cos(alpha_o), f_L(1) = 0.9993 and
  // f_V(0) = 1.0023 by the published coefficients
  const S at_opt = hill_tension(l_ts + l_o * std::cos(alpha_o), 0, 1);
  CHECK(at_opt / (f_max * std::cos(alpha_o)) == Approx(0.99934 * 1.00232).epsilon(2e-4));
  // the passive force: none up to the optimal length, rising beyond it
  CHECK(hill_tension(l_ts + l_o * std::cos(alpha_o), 0, 0) == Approx(0).margin(1e-9));
  CHECK(hill_tension(l_ts + 0.14, 0, 0) > 0.1 * f_max);
}

TEST_CASE("HillContraction: a muscle lengthened or shortened at constant speed gives the force-velocity curve",
          "[tissue][contraction]") {
  const S length = l_ts + l_o * std::cos(alpha_o);
  for (S vn = -1.2; vn <= 1.0 + 1e-9; vn += 0.1) {
    const S rate = vn * v_max * l_o / std::cos(alpha_o);  // the fibre's normalised speed is vn
    CHECK(hill_tension(length, rate, 1) == Approx(expected(length, rate, 1)).epsilon(1e-12).margin(1e-9));
  }
  // shortening at the maximum speed leaves almost nothing; lengthening gives more than isometric
  CHECK(hill_tension(length, -v_max * l_o / std::cos(alpha_o), 1) < 0.02 * f_max);
  CHECK(hill_tension(length, 0.5 * v_max * l_o, 1) > 1.3 * hill_tension(length, 0, 1));
}

TEST_CASE("DeGroote2016Curves: continuous at v = 0 and where they are clamped", "[tissue][contraction]") {
  using C = sinew::DeGroote2016Curves;
  const S e = 1e-9;
  CHECK(C::velocity(e) - C::velocity(-e) == Approx(0).margin(1e-7));
  CHECK(C::velocity(0.0) == Approx(fv(0)).epsilon(1e-14));
  // f_V reaches 0 where the published form crosses it, v = -(sinh(0.886 / 0.318) + 0.374) / 8.149,
  // and stays there
  S lo = -1.2, hi = -0.9;
  for (int i = 0; i < 60; ++i) (C::velocity(0.5 * (lo + hi)) > 0 ? hi : lo) = 0.5 * (lo + hi);
  CHECK(lo == Approx(-(std::sinh(0.886 / 0.318) + 0.374) / 8.149).epsilon(1e-9));
  CHECK(C::velocity(lo - e) == Approx(0).margin(1e-7));
  CHECK(C::velocity(hi + e) == Approx(0).margin(1e-7));
  CHECK(C::velocity(-3.0) == 0);
  // f_PE is 0 up to the optimal length and continuous there
  CHECK(C::passive(1.0 - e) == 0);
  CHECK(C::passive(1.0 + e) == Approx(0).margin(1e-8));
  CHECK(C::passive(1.6) == Approx(fpe(1.6)).epsilon(1e-14));
  // f_L: positive, continuous, peaking near the optimal length
  S best = 0, at = 0;
  for (S l = 0.4; l < 1.8; l += 1e-3)
    if (C::active_length(l) > best) best = C::active_length(l), at = l;
  CHECK(at == Approx(1.0).margin(0.02));
  CHECK(best == Approx(1.0).margin(0.01));
}

TEST_CASE("ActivationDynamics: an excitation step and its release follow the closed forms", "[tissue][contraction]") {
  const sinew::ActivationDynamics<S> d{0.01, 0.04};
  // da/dt = (1 - a) / (t_act (0.5 + 1.5 a)) from 0: t / t_act = -2 ln(1 - a) - 1.5 a
  // da/dt = -a (0.5 + 1.5 a) / t_deact from 1: t / t_deact = 2 ln((0.5 + 1.5 a) / (2 a))
  auto invert = [](auto t_of, S t) {  // the activation at time t of a monotone t(a) on (0, 1)
    S lo = 1e-15, hi = 1 - 1e-15;
    const bool rising = t_of(hi) > t_of(lo);
    for (int i = 0; i < 200; ++i) ((t_of(0.5 * (lo + hi)) < t) == rising ? lo : hi) = 0.5 * (lo + hi);
    return 0.5 * (lo + hi);
  };
  auto rise = [](S a) { return 0.01 * (-2 * std::log(1 - a) - 1.5 * a); };
  auto fall = [](S a) { return 0.04 * 2 * std::log((0.5 + 1.5 * a) / (2 * a)); };
  S worst[2] = {0, 0};
  for (const S dt : {1e-4, 1e-3}) {
    S a = 0, worst_rise = 0, worst_fall = 0;
    for (int n = 1; n * dt < 0.05 + 1e-12; ++n) {
      a = d.step(a, 1.0, dt);
      worst_rise = std::max(worst_rise, std::abs(a - invert(rise, n * dt)));
    }
    a = 1;
    for (int n = 1; n * dt < 0.1 + 1e-12; ++n) {
      a = d.step(a, 0.0, dt);
      worst_fall = std::max(worst_fall, std::abs(a - invert(fall, n * dt)));
    }
    INFO("dt " << dt << ": worst rise " << worst_rise << ", worst fall " << worst_fall);
    CHECK(worst_rise < (dt == 1e-4 ? 1e-4 : 1e-2));
    CHECK(worst_fall < (dt == 1e-4 ? 1e-6 : 1e-4));
    worst[dt == 1e-4 ? 0 : 1] = worst_rise;
  }
  // the step is second order: ten times the step, about a hundred times the error
  CHECK(worst[1] / worst[0] > 50);
  // the initial rates give the time constants: t_act / 2 rising from 0, t_deact / 2 falling from 1
  CHECK(d.rate(0.0, 1.0) == Approx(1 / 0.005));
  CHECK(d.rate(1.0, 0.0) == Approx(-2 / 0.04));
  // any step, however long, stays between a and u
  CHECK(d.step(0.2, 0.9, 10.0) == Approx(0.9));
  CHECK(d.step(0.2, 0.9, 10.0) <= 0.9);
}

TEST_CASE("SpringMuscle: set_excitation drives the activation through the muscle's dynamics", "[tissue][contraction]") {
  auto m = sinew::test::hanging_chain<S>(2, 1e3, 0.05, 0.05, 0.2, 0.2, 0.0);
  m.max_force = 100;
  sinew::SpringMuscle<S> muscle({m});
  Started st = start(muscle);
  const sinew::Points<S> px = st.px(), pv = st.pv();
  muscle.set_excitation(0, 1);
  CHECK(muscle.excited(0));
  CHECK(muscle.activation(0) == 0);  // the dynamics move it from the next step
  S a = 0;
  for (int i = 0; i < 100; ++i) {
    muscle.update_tension(px, pv, 1e-4);
    a = m.dynamics.step(a, 1.0, 1e-4);
  }
  CHECK(muscle.activation(0) == Approx(a).epsilon(1e-14));
  CHECK(muscle.contraction_tension(0) == Approx(a * 100).epsilon(1e-14));
  // set_activation takes over again
  muscle.set_activation(0, 0.3);
  CHECK_FALSE(muscle.excited(0));
  muscle.update_tension(px, pv, 1e-4);
  CHECK(muscle.activation(0) == 0.3);
  CHECK(muscle.excitation(0) == 0.3);
}

TEST_CASE("SpringMuscle: bad fibres, time constants, excitations and names are named", "[tissue][contraction][input]") {
  auto spec = [] {
    auto m = sinew::test::hanging_chain<S>(1, 1e3, 0.05, 0.05, 0.2, 0.2, 0.0);
    m.name = "vastus";
    m.max_force = 100;
    return m;
  };
  auto fails = [&](auto change, const char* text) {
    auto m = spec();
    change(m);
    CHECK_THROWS_WITH(sinew::SpringMuscle<S>({m}), Catch::Contains("muscle 'vastus'") && Catch::Contains(text));
  };
  fails([](auto& m) { m.fibre.optimal_length = -1; }, "fibre.optimal_length");
  fails([](auto& m) { m.fibre.tendon_slack = NAN; }, "fibre.tendon_slack");
  fails([](auto& m) { m.fibre.pennation = 1.6; }, "fibre.pennation");
  fails([](auto& m) { m.fibre.max_velocity = 0; }, "fibre.max_velocity");
  fails([](auto& m) { m.dynamics.activation_time = 0; }, "dynamics.activation_time");
  fails([](auto& m) { m.dynamics.deactivation_time = -0.04; }, "dynamics.deactivation_time");
  sinew::SpringMuscle<S> ok({spec()});
  CHECK_THROWS_WITH(ok.set_excitation(0, 1.5), Catch::Contains("muscle 'vastus'") && Catch::Contains("excitation"));
  CHECK_THROWS_WITH(ok.set_excitation(3, 0.5), Catch::Contains("set_excitation: no muscle 3"));
  CHECK_THROWS_WITH(ok.muscle_index("vastus_medialis"), Catch::Contains("no muscle named 'vastus_medialis'") &&
                                                            Catch::Contains("the muscles are 'vastus'"));
  // a tendon that leaves no fibre in the rest length
  auto m = spec();
  m.fibre.tendon_slack = 0.5;
  Hill hill({m});
  CHECK_THROWS_WITH(start(hill), Catch::Contains("fibre.tendon_slack") && Catch::Contains("leaves no fibre"));
}

TEST_CASE("MuscleFibre: literature lengths scale to the chain's rest length", "[tissue][contraction]") {
  auto m = sinew::test::hanging_chain<S>(1, 1e3, 0.05, 0.05, 0.25, 0.25, 0.0);
  m.max_force = 100;
  m.fibre = {0.1, 0.3, 0.0, 10, true};  // a 0.4 m reference muscle on a 0.25 m chain
  Hill muscle({m});
  Started st = start(muscle);
  CHECK(muscle.fibre(0).optimal_length == Approx(0.0625));
  CHECK(muscle.fibre(0).tendon_slack == Approx(0.1875));
  // at rest the fibres are at their optimal length: the passive force is 0
  muscle.update_tension(st.px(), st.pv(), 1e-4);
  CHECK(muscle.contraction_tension(0) == Approx(0).margin(1e-12));
}

TEST_CASE("MuJoCoCurves: MuJoCo's muscle at its default shape", "[tissue][contraction]") {
  using C = sinew::MuJoCoCurves;
  // f_L: 0 outside [0.5, 1.6], 1 at 1, half at the joins a = 0.75 and b = 1.3, continuous
  CHECK(C::active_length(0.49) == 0);
  CHECK(C::active_length(1.61) == 0);
  CHECK(C::active_length(1.0) == 1);
  CHECK(C::active_length(0.75) == Approx(0.5));
  CHECK(C::active_length(1.3) == Approx(0.5));
  CHECK(C::active_length(0.625) == Approx(0.125));  // (x = 0.5)^2 / 2
  const S e = 1e-9;
  for (const S l : {0.5, 0.75, 1.0, 1.3, 1.6})
    CHECK(C::active_length(l + e) - C::active_length(l - e) == Approx(0).margin(1e-7));
  // f_V: 0 at -1, 1 at 0, fvmax = 1.2 from fvmax - 1 = 0.2 on
  CHECK(C::velocity(-1.0) == 0);
  CHECK(C::velocity(-0.5) == Approx(0.25));
  CHECK(C::velocity(0.0) == 1);
  CHECK(C::velocity(0.1) == Approx(1.2 - 0.01 / 0.2));
  CHECK(C::velocity(0.5) == Approx(1.2));
  for (const S v : {-1.0, 0.0, 0.2}) CHECK(C::velocity(v + e) - C::velocity(v - e) == Approx(0).margin(1e-7));
  // f_PE: 0 to 1, fpmax / 2 = 0.65 at b = 1.3, then fpmax / (b - 1) per unit length
  CHECK(C::passive(1.0) == 0);
  CHECK(C::passive(1.3) == Approx(0.65));
  CHECK(C::passive(1.45) == Approx(0.65 + 1.3 * 0.5));
  // a muscle of range (0.75, 1.05) and length range (0.2, 0.3): L_o = 1/3 m, normalised length
  // 0.75 at 0.2 m and 1.05 at 0.3 m
  const auto f = sinew::mujoco_fibre<S>(0.75, 1.05, 0.2, 0.3);
  CHECK(f.optimal_length == Approx(1.0 / 3));
  CHECK(sinew::FibreState<S>::of(f, 0.2, 0.0).length == Approx(0.75));
  CHECK(sinew::FibreState<S>::of(f, 0.3, 0.0).length == Approx(1.05));
  CHECK(sinew::FibreState<S>::of(f, 0.25, 0.5).velocity == Approx(0.5 / (1.5 / 3)));
}
