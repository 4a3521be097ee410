// Non-owning views over structure-of-arrays data. A view is a pointer and a size; it does not
// assume host memory, so the same view type describes a device buffer.
#pragma once

#include <type_traits>

#include <Eigen/Core>

#include "sinew/core/config.hpp"

namespace sinew {

/// A contiguous run of `size` values of type T at `data` (host or device memory).
template <class T>
struct Span {
  using value_type = std::remove_const_t<T>;
  T* data = nullptr;
  index size = 0;

  SINEW_HD T& operator[](index i) const { return data[i]; }
  SINEW_HD T* begin() const { return data; }
  SINEW_HD T* end() const { return data + size; }
  template <class U = T, std::enable_if_t<!std::is_const_v<U>, int> = 0>
  SINEW_HD operator Span<const U>() const {
    return {data, size};
  }
};

/// Three coordinate arrays of `size` points: x[i], y[i], z[i] (structure of arrays).
template <class T>
struct Points {
  using value_type = std::remove_const_t<T>;
  using vector = Eigen::Matrix<value_type, 3, 1>;

  T* x = nullptr;
  T* y = nullptr;
  T* z = nullptr;
  index size = 0;

  SINEW_HD vector get(index i) const { return vector(x[i], y[i], z[i]); }
  template <class V>
  SINEW_HD void set(index i, const V& p) const {
    x[i] = p(0);
    y[i] = p(1);
    z[i] = p(2);
  }
  template <class U = T, std::enable_if_t<!std::is_const_v<U>, int> = 0>
  SINEW_HD operator Points<const U>() const {
    return {x, y, z, size};
  }

  /// The points [first, first + count) of this view.
  SINEW_HD Points sub(index first, index count) const { return {x + first, y + first, z + first, count}; }
};

/// Points laid out as three consecutive blocks of `n` values: x block, y block, z block.
template <class T>
SINEW_HD Points<T> points_in_blocks(T* base, index n) {
  return {base, base + n, base + 2 * n, n};
}

}  // namespace sinew
