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
  /// The contraction forces' potential at the tensions of the step under way, `sum_j t_j l_j`
  /// [J]: at a fixed tension t along a spring of length l, a tension does the work `-t dl`
  /// whatever the path, so the energy bound counts it from positions, not sampled power
  /// (docs/model.md, "Instability").
  S active_potential = 0;
  SINEW_HD TissueEnergy operator+(const TissueEnergy& o) const {
    return {kinetic + o.kinetic, elastic + o.elastic, gravity + o.gravity, active_power + o.active_power,
            active_potential + o.active_potential};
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

// ------------------------------------------------------------------ capabilities

namespace detail {

// what each capability needs of the tissue (docs/concepts/tissue.md, "Capabilities")
template <class T, class = void>
struct offers_surface : std::false_type {};
template <class T>
struct offers_surface<T, std::void_t<decltype(std::declval<const T&>().surface()->muscle_count()),
                                     decltype(std::declval<const T&>().rest_radius(index{})),
                                     decltype(std::declval<const T&>().inverse_mass().data())>> : std::true_type {};
template <class T, class = void>
struct offers_collides : std::false_type {};
template <class T>
struct offers_collides<T, std::void_t<decltype(std::declval<const T&>().inverse_mass().data())>> : std::true_type {};
template <class T, class = void>
struct offers_lattice : std::false_type {};
template <class T>
struct offers_lattice<
    T,
    std::void_t<decltype(std::declval<const T&>().spec().elements), decltype(std::declval<const T&>().element_count()),
                decltype(std::declval<const T&>().quality(std::declval<Points<const typename T::scalar>>()))>>
    : std::true_type {};
template <class T, class = void>
struct offers_muscle_fields : std::false_type {};
template <class T>
struct offers_muscle_fields<T, std::void_t<decltype(std::declval<const T&>().rest_length(index{})),
                                           decltype(std::declval<const T&>().activation(index{}))>> : std::true_type {};
template <class T, class = void>
struct offers_fastest_mode : std::false_type {};
template <class T>
struct offers_fastest_mode<T, std::void_t<decltype(std::declval<const T&>().fastest_mode())>> : std::true_type {};
template <class T, class = void>
struct offers_energy_scale : std::false_type {};
template <class T>
struct offers_energy_scale<T, std::void_t<decltype(std::declval<const T&>().energy_scale())>> : std::true_type {};
template <class T, class = void>
struct offers_after_step : std::false_type {};
template <class T>
struct offers_after_step<
    T, std::void_t<decltype(std::declval<T&>().after_step(std::declval<const Pose<typename T::scalar>*>(),
                                                          std::declval<Points<const typename T::scalar>>()))>>
    : std::true_type {};
template <class T, class = void>
struct offers_tension : std::false_type {};
template <class T>
struct offers_tension<T,
                      std::void_t<decltype(std::declval<T&>().update_tension(
                                      std::declval<Points<const typename T::scalar>>(),
                                      std::declval<Points<const typename T::scalar>>(), typename T::scalar{})),
                                  decltype(std::declval<T&>().commit_tension(
                                      std::declval<const Serial&>(), std::declval<Points<const typename T::scalar>>())),
                                  decltype(T::contraction::state_dependent)>> : std::true_type {};
/// A visitor of any vector of a tissue (visit_arrays' argument).
struct AnyArrayVisitor {
  template <class V>
  void operator()(const V&, bool) const {}
};
template <class T, class = void>
struct offers_device_arrays : std::false_type {};
template <class T>
struct offers_device_arrays<T, std::void_t<decltype(std::declval<const T&>().visit_arrays(AnyArrayVisitor{}))>>
    : std::true_type {};
/// `constrain` as one pass under the scene's policy E (optional, with `attachments`).
template <class T, class E, class = void>
struct offers_exec_constrain : std::false_type {};
template <class T, class E>
struct offers_exec_constrain<
    T, E,
    std::void_t<decltype(std::declval<const T&>().constrain(
        std::declval<const E&>(), std::declval<const Pose<typename T::scalar>*>(),
        std::declval<Points<typename T::scalar>>(), std::declval<Points<typename T::scalar>>()))>> : std::true_type {};

// a declared capability: T::capabilities::name, false where the struct or the member is absent
#define SINEW_DECLARED_CAPABILITY(name)        \
  template <class T, class = void>             \
  struct declares_##name : std::false_type {}; \
  template <class T>                           \
  struct declares_##name<T, std::enable_if_t<T::capabilities::name>> : std::true_type {};
SINEW_DECLARED_CAPABILITY(surface)
SINEW_DECLARED_CAPABILITY(collides)
SINEW_DECLARED_CAPABILITY(lattice)
SINEW_DECLARED_CAPABILITY(recordable)
SINEW_DECLARED_CAPABILITY(fastest_mode)
SINEW_DECLARED_CAPABILITY(energy_scale)
SINEW_DECLARED_CAPABILITY(after_step)
SINEW_DECLARED_CAPABILITY(device_arrays)
SINEW_DECLARED_CAPABILITY(tension)
#undef SINEW_DECLARED_CAPABILITY

/// The older declaration of `collides`: `static constexpr bool collides_with_muscles = true`.
template <class T, class = void>
struct flags_collides : std::false_type {};
template <class T>
struct flags_collides<T, std::enable_if_t<T::collides_with_muscles>> : std::true_type {};

template <class T, class = void>
struct has_capabilities : std::false_type {};
template <class T>
struct has_capabilities<T, std::void_t<typename T::capabilities>> : std::true_type {};

}  // namespace detail

/// What a tissue offers beyond the Tissue concept (points and attachments), each a small named
/// capability that the scene, the collision rules, the recorder, `diagnose` and `suggest_dt`
/// read here and nowhere else (docs/concepts/tissue.md, "Capabilities"):
///  - surface: `surface()`, a `const MuscleSurface<S>*` (or null): closed muscle surfaces about
///    axis chains of its points, with `rest_radius(m)` and `inverse_mass()`; rules keep fat out
///    of them and move their axes out of bones, `diagnose` reports their volume;
///  - collides: its free points are kept out of surfaces and bones (`inverse_mass()`: 0 marks an
///    attached point, which the rules leave alone);
///  - lattice: a hexahedral lattice, `spec()` (points, elements, surface quads), `element_count()`
///    and `quality(x)`, for `diagnose` and the recorder;
///  - recordable: the recorder draws it (its surfaces, with `rest_length(m)` and `activation(m)`;
///    its lattice);
///  - fastest_mode: `fastest_mode()`, its fastest mode's frequency and damping, for `suggest_dt`;
///  - energy_scale: `energy_scale()`, the energy its actuators can supply, for the energy bound;
///  - after_step: `after_step(poses, x)`, derived geometry (surfaces) after each step;
///  - device_arrays: `visit_arrays(f)` and the kernel forms of its passes, for a memory space;
///  - tension: contraction forces held over a step, `update_tension(x, v, dt)` at each step's
///    start (activation dynamics, a state-dependent contraction), `commit_tension(exec, x)` for
///    the work of their change, and `contraction::state_dependent`; its energy's
///    `active_potential` is then the energy bound's measure of their work.
/// A tissue declares them in one place, a nested `struct capabilities` of `static constexpr bool`
/// members (an absent one is false), and each declared one is checked against its members. A
/// tissue without that struct has each capability whose members it has.
template <class T>
struct tissue_capabilities {
 private:
  static constexpr bool declared = detail::has_capabilities<T>::value;
  template <template <class, class> class Declares, bool offered>
  static constexpr bool pick() {
    if constexpr (declared)
      return Declares<T, void>::value;
    else
      return offered;
  }

 public:
  static constexpr bool surface = pick<detail::declares_surface, detail::offers_surface<T>::value>();
  static constexpr bool collides = pick<detail::declares_collides, detail::flags_collides<T>::value>();
  static constexpr bool lattice = pick<detail::declares_lattice, detail::offers_lattice<T>::value>();
  static constexpr bool recordable = pick<detail::declares_recordable, false>();
  static constexpr bool fastest_mode = pick<detail::declares_fastest_mode, detail::offers_fastest_mode<T>::value>();
  static constexpr bool energy_scale = pick<detail::declares_energy_scale, detail::offers_energy_scale<T>::value>();
  static constexpr bool after_step = pick<detail::declares_after_step, detail::offers_after_step<T>::value>();
  static constexpr bool device_arrays = pick<detail::declares_device_arrays, detail::offers_device_arrays<T>::value>();
  static constexpr bool tension = pick<detail::declares_tension, detail::offers_tension<T>::value>();

  static_assert(!surface || detail::offers_surface<T>::value,
                "sinew: the tissue declares the capability 'surface' but lacks surface() (a const MuscleSurface<S>*), "
                "rest_radius(m) or inverse_mass(); see docs/concepts/tissue.md");
  static_assert(!collides || detail::offers_collides<T>::value,
                "sinew: the tissue declares the capability 'collides' but lacks inverse_mass(); see "
                "docs/concepts/tissue.md");
  static_assert(!lattice || detail::offers_lattice<T>::value,
                "sinew: the tissue declares the capability 'lattice' but lacks spec(), element_count() or quality(x); "
                "see docs/concepts/tissue.md");
  static_assert(!recordable || lattice || (surface && detail::offers_muscle_fields<T>::value),
                "sinew: the tissue declares the capability 'recordable' but has neither a lattice nor a surface with "
                "rest_length(m) and activation(m); see docs/concepts/tissue.md");
  static_assert(!fastest_mode || detail::offers_fastest_mode<T>::value,
                "sinew: the tissue declares the capability 'fastest_mode' but lacks fastest_mode(); see "
                "docs/concepts/tissue.md");
  static_assert(!energy_scale || detail::offers_energy_scale<T>::value,
                "sinew: the tissue declares the capability 'energy_scale' but lacks energy_scale(); see "
                "docs/concepts/tissue.md");
  static_assert(!after_step || detail::offers_after_step<T>::value,
                "sinew: the tissue declares the capability 'after_step' but lacks after_step(poses, x); see "
                "docs/concepts/tissue.md");
  static_assert(!tension || detail::offers_tension<T>::value,
                "sinew: the tissue declares the capability 'tension' but lacks update_tension(x, v, dt), "
                "commit_tension(exec, x) or contraction::state_dependent; see docs/concepts/tissue.md");
  static_assert(!device_arrays || detail::offers_device_arrays<T>::value,
                "sinew: the tissue declares the capability 'device_arrays' but lacks visit_arrays(f); see "
                "docs/concepts/tissue.md");
};

}  // namespace sinew
