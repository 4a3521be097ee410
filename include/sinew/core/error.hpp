// The exceptions sinew throws on the host: bad input at set-up, an output that cannot be written,
// and a run that went unstable.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

#include "sinew/core/config.hpp"

namespace sinew {

/// Base of every error sinew reports.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Input that cannot describe a physical model (negative mass, dt <= 0, unknown bone, ...).
class InvalidInput : public Error {
 public:
  using Error::Error;
};

/// An output file that cannot be written (a missing folder, no permission, a full disk); the
/// message names the file.
class OutputError : public Error {
 public:
  using Error::Error;
};

/// A step produced NaN or Inf, or an energy jump beyond the documented bound.
class Unstable : public Error {
 public:
  Unstable(index step, std::string tissue, index element, const std::string& what)
      : Error("sinew: unstable at step " + std::to_string(step) + " in " + tissue + ", element " +
              std::to_string(element) + ": " + what),
        step_(step),
        tissue_(std::move(tissue)),
        element_(element) {}

  /// The step (counted from 0) whose result failed the check.
  index step() const { return step_; }
  /// The tissue (or "skeleton") that holds the failing element.
  const std::string& tissue() const { return tissue_; }
  /// The point or joint within that tissue; -1 where the failure is global (energy).
  index element() const { return element_; }

 private:
  index step_;
  std::string tissue_;
  index element_;
};

namespace detail {

/// Throws InvalidInput with `message` unless `ok`.
inline void require(bool ok, const std::string& message) {
  if (!ok) throw InvalidInput("sinew: " + message);
}
/// The same for a fixed message, which becomes a string only on failure (a literal longer than
/// std::string's small buffer would be allocated at every call).
inline void require(bool ok, const char* message) {
  if (!ok) throw InvalidInput(std::string("sinew: ") + message);
}

/// Throws InvalidInput with the message `make()` builds; the message is built only on failure
/// (for checks inside loops over many elements).
template <class Make>
inline void require_lazy(bool ok, const Make& make) {
  if (!ok) throw InvalidInput("sinew: " + make());
}

}  // namespace detail
}  // namespace sinew
