// Execution policies: every index runs once, and reductions are bitwise the same on any
// policy and thread count.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#if defined(_OPENMP)
#include <omp.h>
#endif

#include <catch2/catch.hpp>
#include <sinew/exec/concept.hpp>
#include <sinew/exec/openmp.hpp>
#include <sinew/exec/serial.hpp>
#include <sinew/kernels/grid_shape_matching.hpp>
#include <sinew/kernels/shape_matching.hpp>
#include <sinew/kernels/spring.hpp>
#include <sinew/tissue/attachments.hpp>

TEMPLATE_TEST_CASE("for_each: every index is visited exactly once", "[exec]", sinew::Serial, sinew::OpenMP) {
  for (sinew::index n : {0, 1, 17, 100000}) {
    std::vector<int> hits(static_cast<std::size_t>(n), 0);
    int* h = hits.data();
    TestType policy{};
    if constexpr (std::is_same_v<TestType, sinew::OpenMP>) policy.serial_below = 0;
    sinew::for_each(policy, n, [=](sinew::index i) { h[i] += 1; });
    CHECK(std::count(hits.begin(), hits.end(), 1) == n);
  }
}

namespace {
/// Halves each input; a subnormal result (FLT_MIN / 2) or input is zero where the kernel asks for
/// the flush (flush_subnormals).
template <bool Flush>
struct Halve {
  static constexpr bool flush_subnormals = Flush;
  const float* in;
  float* out;
  void operator()(sinew::index i) const { out[i] = in[i] * 0.5f; }
};
}  // namespace

TEMPLATE_TEST_CASE(
    "for_each: a kernel that asks for it runs with subnormal numbers flushed to zero, the modes restored", "[exec]",
    sinew::Serial, sinew::OpenMP) {
  static_assert(sinew::detail::flushes_subnormals_v<sinew::kernels::GridFit<float, 1>> &&
                    sinew::detail::flushes_subnormals_v<sinew::kernels::ElementFit<double, 3>> &&
                    sinew::detail::flushes_subnormals_v<sinew::kernels::Shifted<Halve<true>>> &&
                    !sinew::detail::flushes_subnormals_v<sinew::kernels::Shifted<Halve<false>>> &&
                    !sinew::detail::flushes_subnormals_v<sinew::kernels::GridGoalAccel<float>>,
                "the fits ask for the flush, Shifted passes it on, the gathers do not");
#if !defined(__SSE__)
  WARN("the flush is x86's (MXCSR) only; not checked here");
#else
  // in each thread's share: the smallest normal float (halved: a subnormal), a subnormal input
  // (taken as zero) and 1 (halved exactly)
  const float tiny = std::numeric_limits<float>::min(), sub = tiny / 4;
  REQUIRE(std::fpclassify(sub) == FP_SUBNORMAL);
  const sinew::index n = 3000;
  std::vector<float> in(static_cast<std::size_t>(n)), out(in.size(), -1.0f);
  for (sinew::index i = 0; i < n; ++i) in[static_cast<std::size_t>(i)] = i % 3 == 0 ? tiny : i % 3 == 1 ? sub : 1.0f;
  TestType policy{};
  if constexpr (std::is_same_v<TestType, sinew::OpenMP>) policy.serial_below = 0, policy.threads = 2;
  // the modes (the exception flags, bits 0 to 5, are the arithmetic's to set)
  const auto modes = [] { return _mm_getcsr() & ~0x3Fu; };
  const unsigned before = modes();
  sinew::for_each(policy, n, Halve<true>{in.data(), out.data()});
  CHECK(modes() == before);
  for (sinew::index i = 0; i < n; ++i) CHECK(out[static_cast<std::size_t>(i)] == (i % 3 == 2 ? 0.5f : 0.0f));
  sinew::for_each(policy, n, Halve<false>{in.data(), out.data()});
  CHECK(modes() == before);
  const float half_tiny = tiny / 2, half_sub = sub / 2;
  for (sinew::index i = 0; i < n; ++i)
    CHECK(out[static_cast<std::size_t>(i)] == (i % 3 == 0 ? half_tiny : i % 3 == 1 ? half_sub : 0.5f));
#endif
}

TEST_CASE("reduce: bitwise equal on Serial and on 1 and 2 OpenMP threads", "[exec]") {
  // terms of very different size make the sum depend on the order of additions
  const sinew::index n = 1000003;
  auto term = [](sinew::index i) { return std::sin(double(i)) * std::pow(10.0, double(i % 13) - 6); };
  const double serial = sinew::reduce(sinew::Serial{}, n, 0.0, term);
  const double one = sinew::reduce(sinew::OpenMP{0, 1}, n, 0.0, term);
  const double two = sinew::reduce(sinew::OpenMP{0, 2}, n, 0.0, term);
  CHECK(serial == one);
  CHECK(serial == two);
  // and it is the sum: compare with a pairwise-free long double reference within rounding
  long double ref = 0;
  for (sinew::index i = 0; i < n; ++i) ref += term(i);
  CHECK(serial == Approx(double(ref)).epsilon(1e-12));
}

TEST_CASE("execution concept: the built-in policies model it, a plain int does not", "[exec]") {
  STATIC_REQUIRE(sinew::is_execution_policy_v<sinew::Serial>);
  STATIC_REQUIRE(sinew::is_execution_policy_v<sinew::OpenMP>);
  STATIC_REQUIRE_FALSE(sinew::is_execution_policy_v<int>);
}

namespace {
/// The OpenMP thread number of the caller (0 without OpenMP).
int this_thread() {
#if defined(_OPENMP)
  return omp_get_thread_num();
#else
  return 0;
#endif
}

/// A kernel whose index is a block of 256 elements, recording the thread of each block.
struct BlockKernel {
  static constexpr int block_size = 256;
  int* thread;
  void operator()(sinew::index b) const { thread[b] = this_thread(); }
};
}  // namespace

TEST_CASE("OpenMP: a blocked kernel's pass counts its elements against serial_below", "[exec]") {
  STATIC_REQUIRE(sinew::detail::elements_per_index<BlockKernel>::value == 256);
  STATIC_REQUIRE(sinew::detail::elements_per_index<sinew::kernels::SpringChainAccelBlocked<double>>::value == 256);
  auto plain = [](sinew::index) {};
  STATIC_REQUIRE(sinew::detail::elements_per_index<decltype(plain)>::value == 1);
  // the attached points' passes count one element an entry
  STATIC_REQUIRE(sinew::detail::elements_per_index<sinew::kernels::MoveAttached<double>>::value == 1);
  STATIC_REQUIRE(sinew::detail::elements_per_index<sinew::kernels::MoveAttachedRun<double>>::value == 1);
  // 100 blocks are 25 600 elements, past the default threshold of 16 384: they run in parallel;
  // 50 blocks (12 800 elements) run on the calling thread
  for (const sinew::index blocks : {100, 50}) {
    std::vector<int> thread(std::size_t(blocks), -1);
    sinew::OpenMP two;
    two.threads = 2;
    sinew::for_each(two, blocks, BlockKernel{thread.data()});
    const bool parallel = std::count(thread.begin(), thread.end(), 0) < blocks;
#if defined(_OPENMP)
    CHECK(parallel == (blocks * 256 >= two.serial_below));
#else
    CHECK_FALSE(parallel);
#endif
  }
}

TEST_CASE("OpenMP: a team of one thread runs every pass on the calling thread", "[exec]") {
  // a parallel region with one thread costs its overhead and gives nothing (docs/benchmarks.md)
  sinew::OpenMP one{0, 1};
  std::vector<int> in_region(1000, -1);
  sinew::for_each(one, 1000, [&](sinew::index i) {
#if defined(_OPENMP)
    in_region[std::size_t(i)] = omp_in_parallel();
#else
    in_region[std::size_t(i)] = 0;
#endif
  });
  CHECK(std::count(in_region.begin(), in_region.end(), 0) == 1000);
#if defined(_OPENMP)
  // with two threads and no threshold the same pass runs in a region
  sinew::OpenMP two{0, 2};
  sinew::for_each(two, 1000, [&](sinew::index i) { in_region[std::size_t(i)] = omp_in_parallel(); });
  CHECK(std::count(in_region.begin(), in_region.end(), 1) == 1000);
#endif
}

TEST_CASE("OpenMP: step_policy runs a light scene on one thread and a heavy one wholly in parallel", "[exec]") {
  sinew::OpenMP p;
  p.threads = 2;
  p.scene_serial_below_points = 10000;
  const sinew::OpenMP light = sinew::step_policy(p, sinew::index(9999));
  CHECK(light.threads == 1);
  CHECK(light.serial_below == p.serial_below);
  const sinew::OpenMP heavy = sinew::step_policy(p, sinew::index(10000));
  CHECK(heavy.threads == 2);
  CHECK(heavy.serial_below == 1024);
  // the threshold 0 makes every scene parallel; a lower per-pass threshold is kept
  p.scene_serial_below_points = 0;
  p.serial_below = 0;
  CHECK(sinew::step_policy(p, sinew::index(0)).serial_below == 0);
  // a policy without step_policy is kept as it is
  STATIC_REQUIRE(sinew::detail::has_step_policy<sinew::OpenMP>::value);
  STATIC_REQUIRE_FALSE(sinew::detail::has_step_policy<sinew::Serial>::value);
  CHECK(sinew::detail::step_policy_for(p, 1e9).threads == 2);
}

TEST_CASE("OpenMP: a pass split by runs gives each thread the values of its points", "[exec]") {
  // two tissues of 40 000 and 30 001 points, then 7 joint values, as a scene lays out its flat
  // state (x, y and z blocks: six runs, then the rest); passes of the tissues' points and of the
  // flat state on two threads, every pass parallel
  const sinew::index points[2] = {40000, 30001};
  const sinew::index runs[6] = {points[0], points[0], points[0], points[1], points[1], points[1]};
  const sinew::index size = 3 * (points[0] + points[1]) + 7;
  sinew::OpenMP two{0, 2};
  two.runs = sinew::RunSplit{runs, 6, size};
  std::vector<int> flat(std::size_t(size), -1), visits(std::size_t(size), 0);
  int* f = flat.data();
  int* v = visits.data();
  sinew::for_each(two, size, [=](sinew::index i) {
    f[i] = this_thread();
    v[i] += 1;
  });
  CHECK(std::count(visits.begin(), visits.end(), 1) == size);
  sinew::index start = 0;
  for (const sinew::index m : points) {
    // a pass over this tissue's points (its length is not the split's: an even split)
    std::vector<int> by_point(std::size_t(m), -1);
    int* b = by_point.data();
    sinew::for_each(two, m, [=](sinew::index p) { b[p] = this_thread(); });
    sinew::index mismatched = 0;
    for (sinew::index p = 0; p < m; ++p)
      for (sinew::index c = 0; c < 3; ++c)
        mismatched += flat[std::size_t(start + c * m + p)] != by_point[std::size_t(p)];
    CHECK(mismatched == 0);
#if defined(_OPENMP)
    // both threads took part
    CHECK(std::count(by_point.begin(), by_point.end(), 1) == m - m / 2);
#endif
    start += 3 * m;
  }
}

namespace {
/// A pass of uneven cost: its indices go to the threads in turn, 4 at a time.
struct Interleaved {
  static constexpr sinew::index interleave = 4;
  int* thread;
  int* visits;
  void operator()(sinew::index i) const {
    thread[i] = this_thread();
    visits[i] += 1;
  }
};
}  // namespace

TEST_CASE("OpenMP: a kernel of uneven cost goes to the threads in chunks of its interleave, in turn", "[exec]") {
  // 4099 indices (not a multiple of the chunk) on two threads, every pass parallel
  const sinew::index n = 4099;
  std::vector<int> thread(std::size_t(n), -1), visits(std::size_t(n), 0);
  sinew::for_each(sinew::OpenMP{0, 2}, n, Interleaved{thread.data(), visits.data()});
  CHECK(std::count(visits.begin(), visits.end(), 1) == n);
#if defined(_OPENMP)
  // index i runs on thread (i / 4) mod 2: chunk c = i / 4 on thread c mod 2
  sinew::index elsewhere = 0;
  for (sinew::index i = 0; i < n; ++i) elsewhere += thread[std::size_t(i)] != int((i / 4) % 2);
  CHECK(elsewhere == 0);
#endif
  // a team of one runs it whole on the calling thread
  std::fill(visits.begin(), visits.end(), 0);
  sinew::for_each(sinew::OpenMP{0, 1}, n, Interleaved{thread.data(), visits.data()});
  CHECK(std::count(visits.begin(), visits.end(), 1) == n);
}
