// The Tissue concept: a model of mass points that fills their accelerations and couples to the
// skeleton through attachments (docs/concepts/tissue.md).
#pragma once

#include <string>
#include <type_traits>
#include <utility>

#include <Eigen/Core>

#include "sinew/core/config.hpp"
#include "sinew/core/view.hpp"
#include "sinew/exec/concept.hpp"
#include "sinew/exec/serial.hpp"
#include "sinew/skeleton/skeleton.hpp"

namespace sinew {

/// Energy terms of a tissue [J] and the power of its active forces [W].
template <class S>
struct TissueEnergy {
  S kinetic = 0, elastic = 0, gravity = 0;
  /// Rate at which contraction forces do work on the tissue (positive while it shortens).
  S active_power = 0;
  SINEW_HD TissueEnergy operator+(const TissueEnergy& o) const {
    return {kinetic + o.kinetic, elastic + o.elastic, gravity + o.gravity, active_power + o.active_power};
  }
};

/// A bound on a tissue's fastest mode, for suggest_dt (scene/stability.hpp): angular frequency
/// [rad/s], its damping ratio, and where it is. A tissue may offer `fastest_mode()`.
template <class S>
struct FastestMode {
  S omega = 0;
  S zeta = 0;
  std::string where;
};

namespace detail {

struct probe_sink {
  template <class S>
  void operator()(index, const Eigen::Matrix<S, 3, 1>&, const Eigen::Matrix<S, 3, 1>&) const {}
};

template <class T, class = void>
struct is_tissue : std::false_type {};

template <class T>
struct is_tissue<
    T,
    std::void_t<
        typename T::scalar, decltype(std::declval<const T&>().point_count()),
        decltype(std::declval<T&>().bind(std::declval<const Skeleton<typename T::scalar>&>())),
        decltype(std::declval<T&>().initial_state(std::declval<const Pose<typename T::scalar>*>(),
                                                  std::declval<Points<typename T::scalar>>(),
                                                  std::declval<Points<typename T::scalar>>())),
        decltype(std::declval<const T&>().accelerations(
            std::declval<const Serial&>(), typename T::scalar{}, std::declval<Points<const typename T::scalar>>(),
            std::declval<Points<const typename T::scalar>>(), std::declval<Points<typename T::scalar>>(),
            std::declval<Eigen::Matrix<typename T::scalar, 3, 1>>())),
        decltype(std::declval<const T&>().constrain(std::declval<const Pose<typename T::scalar>*>(),
                                                    std::declval<Points<typename T::scalar>>(),
                                                    std::declval<Points<typename T::scalar>>())),
        decltype(std::declval<const T&>().attachment_forces(std::declval<Points<const typename T::scalar>>(),
                                                            std::declval<Points<const typename T::scalar>>(),
                                                            probe_sink{})),
        decltype(std::declval<const T&>().energy(
            std::declval<const Serial&>(), std::declval<Points<const typename T::scalar>>(),
            std::declval<Points<const typename T::scalar>>(), std::declval<Eigen::Matrix<typename T::scalar, 3, 1>>())),
        decltype(std::declval<const T&>().describe_point(index{}))>> : std::true_type {};

}  // namespace detail

/// True when T models the Tissue concept.
template <class T>
inline constexpr bool is_tissue_v = detail::is_tissue<T>::value;

}  // namespace sinew
