// The Integrator concept and the state views it works on. An integrator advances a System, an
// object with flat position and velocity arrays and an acceleration function
// (docs/concepts/integrator.md).
#pragma once

#include <type_traits>
#include <utility>

#include "sinew/core/config.hpp"
#include "sinew/exec/serial.hpp"

namespace sinew {

/// Mutable view of a state: n positions q and n velocities v (generalised coordinates).
template <class S>
struct StateView {
  S* q;
  S* v;
  index n;
};

/// Read-only view of a state.
template <class S>
struct ConstStateView {
  const S* q;
  const S* v;
  index n;
  ConstStateView(const S* q_, const S* v_, index n_) : q(q_), v(v_), n(n_) {}
  ConstStateView(StateView<S> s) : q(s.q), v(s.v), n(s.n) {}  // NOLINT: views convert freely
};

/// Scratch arrays an integrator asked for (`Integrator::scratch_arrays` of them, n values
/// each), owned by the caller so that the integrator itself holds no heap.
template <class S>
struct Workspace {
  S* const* arrays;
  int count;
  index n;
  S* operator[](int k) const { return arrays[k]; }
};

namespace detail {

/// The least a System offers an integrator; used to check integrators at compile time.
template <class S>
struct archetype_system {
  using scalar = S;
  StateView<S> state();
  void constrain(StateView<S>);
  void accelerations(S t, ConstStateView<S> s, S* a);
};

template <class I, class S, class = void>
struct has_scratch : std::false_type {};
template <class I, class S>
struct has_scratch<I, S, std::enable_if_t<std::is_convertible_v<decltype(I::scratch_arrays), int>>> : std::true_type {};

template <class I, class S, class = void>
struct has_step : std::false_type {};
template <class I, class S>
struct has_step<
    I, S,
    std::void_t<decltype(std::declval<const I&>().step(
        std::declval<archetype_system<S>&>(), std::declval<const Serial&>(), S{}, S{}, std::declval<Workspace<S>>()))>>
    : std::true_type {};

}  // namespace detail

/// True when I models the Integrator concept for scalar S.
template <class I, class S>
inline constexpr bool is_integrator_v =
    std::is_trivially_copyable_v<I>&& detail::has_scratch<I, S>::value&& detail::has_step<I, S>::value;

}  // namespace sinew
