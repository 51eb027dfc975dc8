#pragma once
/// \file Errors for input a user can fix (bad scene key, truncated dump, wrong shape).
/// Only cli/main.cpp catches them: exit code 2 for InputError, 1 for anything else.
#include <stdexcept>
#include <string>

namespace tx {

/// An error in user input. what() starts at the input location, e.g.
/// `scene.toml:14: membrane.thickness = -0.5 mm: must be > 0` or
/// `run.h5: /frames/3/groups/grain_grain/force: expected shape (N,3), got (N,2)`.
class InputError : public std::runtime_error {
 public:
  /// \param location "file:line", "file: /dataset" or "--set" (may be empty)
  /// \param message  what is wrong, naming the field
  InputError(const std::string& location, const std::string& message)
      : std::runtime_error(location.empty() ? message : location + ": " + message),
        location_(location),
        message_(message) {}
  /// Convenience: file and line number.
  InputError(const std::string& file, long line, const std::string& message)
      : InputError(file + ":" + std::to_string(line), message) {}
  const std::string& location() const noexcept { return location_; }
  const std::string& message() const noexcept { return message_; }

 private:
  std::string location_, message_;
};

/// An internal invariant was violated (a bug, not bad input).
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

}  // namespace tx
