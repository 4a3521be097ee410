// NoCollision: the rule that does nothing and compiles to nothing.
#pragma once

namespace sinew {

/// No collision handling. The scene skips the collision pass at compile time.
struct NoCollision {
  static constexpr bool active = false;
};

}  // namespace sinew
