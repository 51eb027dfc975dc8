#pragma once
/// \file Errors of the simulator that models (lateral boundaries, contact laws) raise and the
/// driver reports. Models include this header, never the driver's.
///  - SimulationError: the run became unstable or a model failed (a grain escaped); not bad
///    input. The CLI reports it with the frames written so far (exit 2: change the scene).
///  - ParameterError: a model's parameter is out of its range. It names the scene key
///    ("membrane.rings"), so the driver can give the file:line the user wrote it at.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/error.hpp"

namespace tx::sim {

/// The run became unstable (NaN/Inf, speed blow-up, a grain left the sample). what() names
/// the step, the grain and the likely cause; frames written before stay readable.
class SimulationError : public std::runtime_error {
 public:
  SimulationError(std::int64_t step, std::int64_t grain, const std::string& message)
      : std::runtime_error(message), step_(step), grain_(grain) {}
  std::int64_t step() const { return step_; }
  std::int64_t grain() const { return grain_; }

 private:
  std::int64_t step_, grain_;
};

/// A model's parameter is invalid. `key` is the scene key the value came from
/// ("membrane.rings"); the message starts with it ("membrane.rings = -1: must be >= 0").
/// Thrown by a model that does not know where the scene wrote the key: location() is
/// "[<table>]" until the driver rethrows it as an InputError at the key's file:line
/// (`Scene::location(key)`).
class ParameterError : public InputError {
 public:
  ParameterError(std::string key, const std::string& message)
      : InputError("[" + table_of(key) + "]", message), key_(std::move(key)) {}
  const std::string& key() const noexcept { return key_; }

 private:
  static std::string table_of(const std::string& key) {
    const std::size_t dot = key.rfind('.');
    return dot == std::string::npos ? key : key.substr(0, dot);
  }
  std::string key_;
};

}  // namespace tx::sim
