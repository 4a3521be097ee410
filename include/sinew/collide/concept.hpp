// The Collision concept: a rule the scene applies after each step to keep points out of
// surfaces. A rule with `active = false` is compiled out (docs/concepts/collision.md).
#pragma once

#include <type_traits>

namespace sinew {
namespace detail {

template <class C, class = void>
struct is_collision_rule : std::false_type {};
template <class C>
struct is_collision_rule<C, std::enable_if_t<std::is_same_v<std::remove_cv_t<decltype(C::active)>, bool>>>
    : std::true_type {};

/// A rule that keeps state between steps declares `template <class S> struct State`; the scene
/// owns one, calls `c.begin_step(scene, state)` before each step and `c.resolve(scene, state)`
/// after it. A rule without one is called as `c.resolve(scene)`.
struct NoCollisionState {};
template <class C, class S, class = void>
struct collision_state {
  using type = NoCollisionState;
  static constexpr bool stateful = false;
};
template <class C, class S>
struct collision_state<C, S, std::void_t<typename C::template State<S>>> {
  using type = typename C::template State<S>;
  static constexpr bool stateful = true;
};

}  // namespace detail

/// True when C models the Collision concept.
template <class C>
inline constexpr bool is_collision_rule_v = std::is_trivially_copyable_v<C>&& detail::is_collision_rule<C>::value;

}  // namespace sinew
