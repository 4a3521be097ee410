// Tracking a joint trajectory: the minimum-jerk path against its closed form and its
// derivatives, static optimisation against its Lagrange solution, and the tracker holding the
// knee on a path with the muscles that cross it.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/control/tracking.hpp>
#include <sinew/sinew.hpp>

namespace {
using S = double;
}  // namespace

TEST_CASE("SmoothPath: minimum jerk through the knots, at rest at each", "[control]") {
  const sinew::SmoothPath<S> p({{0.5, 0.0}, {1.5, 2.0}, {2.0, 1.0}});
  CHECK(p.angle(0.0) == 0);
  CHECK(p.angle(0.5) == 0);
  CHECK(p.angle(1.5) == Approx(2.0));
  CHECK(p.angle(3.0) == 1.0);
  // halfway through a segment: half the change, at the peak rate 15/8 d/T, no acceleration
  CHECK(p.angle(1.0) == Approx(1.0));
  CHECK(p.rate(1.0) == Approx(15.0 / 8 * 2.0));
  CHECK(p.acceleration(1.0) == Approx(0).margin(1e-12));
  // a quarter of the way: 10/64 - 15/256 + 6/1024 of the change
  CHECK(p.angle(0.75) == Approx(2.0 * (10.0 / 64 - 15.0 / 256 + 6.0 / 1024)));
  for (const S t : {0.5, 1.5, 2.0}) {
    CHECK(p.rate(t) == Approx(0).margin(1e-12));
    CHECK(p.acceleration(t) == Approx(0).margin(1e-12));
  }
  // the rate and acceleration are the angle's derivatives
  const S h = 1e-5;
  for (const S t : {0.6, 0.9, 1.3, 1.7, 1.95}) {
    CHECK(p.rate(t) == Approx((p.angle(t + h) - p.angle(t - h)) / (2 * h)).epsilon(1e-7));
    CHECK(p.acceleration(t) == Approx((p.rate(t + h) - p.rate(t - h)) / (2 * h)).epsilon(1e-6).margin(1e-6));
  }
  CHECK_THROWS_WITH(sinew::SmoothPath<S>({}), Catch::Contains("no knots"));
  CHECK_THROWS_WITH(sinew::SmoothPath<S>({{0.0, 0.0}, {0.0, 1.0}}), Catch::Contains("times must increase"));
  CHECK_THROWS_WITH(sinew::SmoothPath<S>({{0.0, NAN}}), Catch::Contains("knot 0 is not finite"));
}

TEST_CASE("share_torque: the least sum of squared activations that gives the torque", "[control]") {
  // unsaturated: a = lambda c, lambda = need / sum c^2 (Lagrange)
  const std::vector<S> c = {4.0, 2.0, -3.0};
  auto a = sinew::share_torque(c, 1.0, 3.0);  // need 2
  CHECK(a[0] == Approx(2.0 / 20 * 4));
  CHECK(a[1] == Approx(2.0 / 20 * 2));
  CHECK(a[2] == 0);  // the antagonist would cost more
  CHECK(4 * a[0] + 2 * a[1] + 1.0 == Approx(3.0));
  // the strongest saturates at 1, the others share the rest: 4 + 2 a1 = 5 -> a1 = 0.5
  a = sinew::share_torque(c, 0.0, 5.0);
  CHECK(a[0] == Approx(1));
  CHECK(a[1] == Approx(0.5));
  // beyond what they can give: every helper at 1
  a = sinew::share_torque(c, 0.0, 100.0);
  CHECK(a[0] == Approx(1));
  CHECK(a[1] == Approx(1));
  CHECK(a[2] == 0);
  // the other way: only the muscle that turns that way
  a = sinew::share_torque(c, 0.0, -1.5);
  CHECK(a[0] == 0);
  CHECK(a[1] == 0);
  CHECK(a[2] == Approx(0.5));
  CHECK(sinew::share_torque(c, 2.0, 2.0) == std::vector<S>{0, 0, 0});
}

TEST_CASE("JointTracker: the knee follows a flexion and extension with the muscles that cross it", "[control]") {
  using Knee = sinew::Scene<sinew::SemiImplicitEuler, sinew::NoCollision, sinew::Serial, sinew::SpringMuscle<S>>;
  auto leg = sinew::model::leg_skeleton<S>();
  sinew::SceneOptions<S> o;
  o.dt = 2e-4;
  Knee scene(leg, o, sinew::SpringMuscle<S>(sinew::model::knee_muscles<S>(leg)));
  const sinew::index knee = scene.skeleton().joint_index(sinew::model::LegNames::knee);
  sinew::JointTracker<S> tracker(knee, sinew::SmoothPath<S>({{0.0, 0.0}, {1.0, 1.0}, {2.0, 0.2}}));
  S squares = 0, worst_flexor = 0, worst_extensor = 0;
  int n = 0;
  auto& m = scene.tissue<0>();
  const auto table = sinew::model::knee_muscle_table<S>();
  while (scene.time() < 2.0 - 1e-9) {
    tracker.control<0>(scene);
    scene.step();
    const S e = scene.joint_angle(knee) - tracker.path().angle(scene.time());
    squares += e * e, ++n;
    for (sinew::index i = 0; i < m.muscle_count(); ++i) {
      S& worst = table[std::size_t(i)].flexor ? worst_flexor : worst_extensor;
      worst = std::max(worst, m.activation(i));
    }
  }
  for (sinew::index i = 0; i < m.muscle_count(); ++i) CHECK(tracker.crosses(i));  // all six cross the knee
  const S rms = std::sqrt(squares / n) * 180 / M_PI;
  INFO("RMS " << rms << " deg; peak activation of the flexors " << worst_flexor << ", of the extensors "
              << worst_extensor);
  CHECK(rms < 0.1);           // 0.017 degrees with gcc 12 at -O2
  CHECK(worst_flexor > 0.1);  // the biceps femoris flexes it
  CHECK(tracker.share(0) >= 0);
  CHECK_THROWS_WITH(sinew::JointTracker<S>(knee, tracker.path(), sinew::TrackingOptions<S>{0.0}),
                    Catch::Contains("frequency must be > 0"));
}
