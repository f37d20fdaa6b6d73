// A value or a one-line message saying why there is none.
// The host-side code reports every failure this way so the CLI can print it and exit 2.
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace cms::app {

//! Human-readable reason, phrased as "what was wrong, where, what was expected".
struct Failure {
  std::string message;
};

inline Failure fail(std::string message) { return Failure{std::move(message)}; }

template <class T>
class Outcome {
 public:
  Outcome(T value) : v_(std::move(value)) {}            // NOLINT: implicit on purpose, like std::expected
  Outcome(Failure failure) : v_(std::move(failure)) {}  // NOLINT

  explicit operator bool() const noexcept { return std::holds_alternative<T>(v_); }
  T& value() & { return std::get<T>(v_); }
  const T& value() const& { return std::get<T>(v_); }
  T&& value() && { return std::get<T>(std::move(v_)); }
  const std::string& error() const { return std::get<Failure>(v_).message; }

 private:
  std::variant<T, Failure> v_;
};

//! For operations that produce nothing but may fail.
struct Done {};

}  // namespace cms::app
