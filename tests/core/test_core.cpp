// Core: views over structure-of-arrays blocks, the finiteness test and the errors.
#include <cmath>
#include <limits>
#include <vector>

#include <catch2/catch.hpp>
#include <sinew/core/error.hpp>
#include <sinew/core/math.hpp>
#include <sinew/core/view.hpp>

TEMPLATE_TEST_CASE("Points: x, y and z blocks of one flat array", "[core]", float, double) {
  using S = TestType;
  std::vector<S> flat{0, 1, 2, 10, 11, 12, 20, 21, 22};
  const auto p = sinew::points_in_blocks(flat.data(), 3);
  CHECK(p.get(1) == Eigen::Matrix<S, 3, 1>(1, 11, 21));
  p.set(2, Eigen::Matrix<S, 3, 1>(-1, -2, -3));
  CHECK(flat[2] == -1);
  CHECK(flat[5] == -2);
  CHECK(flat[8] == -3);
  const auto tail = p.sub(1, 2);
  CHECK(tail.size == 2);
  CHECK(tail.get(0) == p.get(1));
}

TEMPLATE_TEST_CASE("is_finite_hd and safe_inverse", "[core]", float, double) {
  using S = TestType;
  CHECK(sinew::detail::is_finite_hd(S(1)));
  CHECK_FALSE(sinew::detail::is_finite_hd(std::numeric_limits<S>::quiet_NaN()));
  CHECK_FALSE(sinew::detail::is_finite_hd(std::numeric_limits<S>::infinity()));
  CHECK_FALSE(sinew::detail::is_finite_hd(-std::numeric_limits<S>::infinity()));
  CHECK(sinew::detail::safe_inverse(S(4)) == S(0.25));
  CHECK(sinew::detail::safe_inverse(S(0)) == 0);
}

TEST_CASE("Unstable: names the step, the tissue and the element", "[core]") {
  const sinew::Unstable e(42, "muscle 'x'", 7, "position is not finite");
  CHECK(e.step() == 42);
  CHECK(e.element() == 7);
  CHECK_THAT(e.what(), Catch::Contains("step 42") && Catch::Contains("muscle 'x'") && Catch::Contains("element 7"));
}
