// Compile-time configuration shared by every layer: the host/device marker, the index type and
// the restrict qualifier and the inlining of kernels.
#pragma once

#include <cstddef>
#include <type_traits>

#if defined(__CUDACC__)
/// Marks a function as callable from host and device code under nvcc; empty elsewhere.
#define SINEW_HD __host__ __device__
#else
#define SINEW_HD
#endif

/// Before a SINEW_HD function template whose arguments may be host-only types (a host visitor
/// lambda, a MeshView over std::vector): nvcc then checks its calls only in the instantiations
/// that run on the device, as CUDA's own libraries do (nv_exec_check_disable).
#if defined(__CUDACC__)
#define SINEW_HD_TEMPLATE _Pragma("nv_exec_check_disable")
#else
#define SINEW_HD_TEMPLATE
#endif

/// Forces a kernel's body inline into the execution policy's loop, so that the loop over elements
/// vectorises (GCC does not inline a large body into an `omp simd` loop on its own).
#if defined(__CUDACC__)
#define SINEW_INLINE __forceinline__
#elif defined(__GNUC__) || defined(__clang__)
#define SINEW_INLINE inline __attribute__((always_inline))
#else
#define SINEW_INLINE inline
#endif

/// Unrolls the next loop of constant trip count completely (a loop over an element's corners),
/// which GCC needs before it vectorises the loop around it.
#if defined(__CUDACC__) || defined(__clang__)
#define SINEW_UNROLL _Pragma("unroll")
#elif defined(__GNUC__)
#define SINEW_UNROLL _Pragma("GCC unroll 16")
#else
#define SINEW_UNROLL
#endif

#if defined(__GNUC__) || defined(__clang__) || defined(__CUDACC__)
#define SINEW_RESTRICT __restrict__
#else
#define SINEW_RESTRICT
#endif

namespace sinew {

/// Signed index type for elements, points and degrees of freedom.
using index = std::ptrdiff_t;

namespace detail {
/// Whether a kernel asks a host policy to run it with subnormal numbers flushed to zero: its static
/// `flush_subnormals` if it has one (the rotation fits), else false (detail::FlushSubnormals).
template <class K, class = void>
inline constexpr bool flushes_subnormals_v = false;
template <class K>
inline constexpr bool flushes_subnormals_v<K, std::void_t<decltype(K::flush_subnormals)>> = K::flush_subnormals;
}  // namespace detail

}  // namespace sinew
