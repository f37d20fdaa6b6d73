// Shared by the libFuzzer targets: a reader that turns the fuzzer's bytes into values,
// and the property check that aborts with a message libFuzzer shows next to the crash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace cms::fuzz {

//! A violated property is a crash for libFuzzer (it keeps the input); the message says which.
[[noreturn]] inline void fail(const char* file, int line, const char* what) noexcept {
  std::fprintf(stderr, "\n*** property violated at %s:%d: %s\n", file, line, what);
  std::fflush(stderr);
  std::abort();
}

//! Reads fixed-size values front to back; past the end every read yields zero bytes,
//! so any input length decodes (short inputs just mean "zeros").
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) noexcept : p_(data), n_(size) {}

  template <class T>
  T take() noexcept {
    T v{};
    std::uint8_t raw[sizeof(T)] = {};
    const std::size_t k = n_ < sizeof(T) ? n_ : sizeof(T);
    if (k > 0) std::memcpy(raw, p_, k);
    p_ += k;
    n_ -= k;
    std::memcpy(&v, raw, sizeof(T));
    return v;
  }
  std::uint8_t byte() noexcept { return take<std::uint8_t>(); }
  bool flag() noexcept { return (byte() & 1U) != 0U; }
  //! Any bit pattern: NaN, inf, subnormals, 1e308 all come out of this.
  double any_double() noexcept { return take<double>(); }
  //! A value in [lo, hi] (16-bit resolution; the bounds themselves are reachable).
  double in_range(double lo, double hi) noexcept {
    const double x = lo + (hi - lo) * static_cast<double>(take<std::uint16_t>()) / 65535.0;
    return x < lo ? lo : (x > hi ? hi : x);  // lo + (hi - lo) may round past hi
  }
  //! The next `k` bytes (fewer at the end); advances past them.
  const std::uint8_t* chunk(std::size_t& k) noexcept {
    if (k > n_) k = n_;
    const std::uint8_t* c = p_;
    p_ += k;
    n_ -= k;
    return c;
  }
  std::size_t left() const noexcept { return n_; }
  bool empty() const noexcept { return n_ == 0; }

 private:
  const std::uint8_t* p_;
  std::size_t n_;
};

}  // namespace cms::fuzz

//! Property check inside a fuzz target (active in every build type, unlike assert).
#define CMS_FUZZ_CHECK(cond, what)                                   \
  do {                                                               \
    if (!(cond)) ::cms::fuzz::fail(__FILE__, __LINE__, what);        \
  } while (false)

//! The same with the values that broke it, printf-style, for the triage of a crash file.
#define CMS_FUZZ_CHECKF(cond, what, ...)                             \
  do {                                                               \
    if (!(cond)) {                                                   \
      std::fprintf(stderr, __VA_ARGS__);                             \
      ::cms::fuzz::fail(__FILE__, __LINE__, what);                   \
    }                                                                \
  } while (false)
