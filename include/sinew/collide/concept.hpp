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

}  // namespace detail

/// True when C models the Collision concept.
template <class C>
inline constexpr bool is_collision_rule_v = std::is_trivially_copyable_v<C>&& detail::is_collision_rule<C>::value;

}  // namespace sinew
