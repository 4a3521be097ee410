// Compile-time configuration shared by every layer: the host/device marker, the index type and
// the restrict qualifier.
#pragma once

#include <cstddef>

#if defined(__CUDACC__)
/// Marks a function as callable from host and device code under nvcc; empty elsewhere.
#define SINEW_HD __host__ __device__
#else
#define SINEW_HD
#endif

#if defined(__GNUC__) || defined(__clang__) || defined(__CUDACC__)
#define SINEW_RESTRICT __restrict__
#else
#define SINEW_RESTRICT
#endif

namespace sinew {

/// Signed index type for elements, points and degrees of freedom.
using index = std::ptrdiff_t;

}  // namespace sinew
