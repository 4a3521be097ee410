// Where a tissue's kernels find the tissue's own arrays: HostArrays hands out the vectors' data;
// a device mirror (sinew::DeviceArrays, scene/device_scene.hpp) hands out its copies of them.
#pragma once

#include <vector>

namespace sinew {

/// A tissue's arrays in the tissue's own vectors (host memory). A tissue's kernel builders take
/// such a map, `arrays(vector)` giving the pointer that its kernels read: this one, or a device
/// mirror's (DeviceArrays), whose kernels then run under a device policy.
struct HostArrays {
  static constexpr bool device_memory = false;
  template <class T>
  T* operator()(std::vector<T>& v) const {
    return v.data();
  }
  template <class T>
  const T* operator()(const std::vector<T>& v) const {
    return v.data();
  }
};

}  // namespace sinew
