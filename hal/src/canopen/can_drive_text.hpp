// Text helpers of CanDrive's fault reasons: bounded formatting into the fixed reason
// buffer, and node lists ("nodes 1-3, 5, 6") for the start-up messages.
#pragma once

#include <cstdarg>
#include <cstddef>
#include <cstdint>
#include <cstdio>

namespace cms::hal::canopen::detail {

inline void vsay(char* buf, std::size_t n, const char* fmt, va_list args) noexcept {
  if (buf == nullptr || n == 0) return;
  if (std::vsnprintf(buf, n, fmt, args) < 0) buf[0] = '\0';
}

// The formatters are C variadic functions on purpose (CERT DCL50-CPP is suppressed for them): with
// format(printf), -Wformat -Werror checks the arguments of every call against its format string at
// compile time, which a parameter pack handing `fmt` on to vsnprintf would not. They write into a
// fixed buffer: no heap, no exceptions, usable in the cycle.
__attribute__((format(printf, 3, 4)))
// NOLINTNEXTLINE(cert-dcl50-cpp): printf-style on purpose, see above
inline void say(char* buf, std::size_t n, const char* fmt, ...) noexcept {
  va_list args;
  va_start(args, fmt);
  vsay(buf, n, fmt, args);
  va_end(args);
}

//! Appends to a NUL-terminated buffer without overrunning it.
class Appender {
 public:
  Appender(char* buf, std::size_t n) noexcept : buf_(buf), n_(n) {
    if (n_ > 0) buf_[0] = '\0';
  }
  __attribute__((format(printf, 2, 3)))
  // NOLINTNEXTLINE(cert-dcl50-cpp): printf-style on purpose, see say()
  void add(const char* fmt, ...) noexcept {
    if (len_ + 1 >= n_) return;
    va_list args;
    va_start(args, fmt);
    const int w = std::vsnprintf(buf_ + len_, n_ - len_, fmt, args);
    va_end(args);
    if (w > 0) len_ = len_ + static_cast<std::size_t>(w) < n_ ? len_ + static_cast<std::size_t>(w) : n_ - 1;
  }

 private:
  char* buf_;
  std::size_t n_;
  std::size_t len_ = 0;
};

//! "node 4" / "nodes 1-3, 5, 6" for the node IDs base + i of the bits i set in
//! `mask` (runs of three or more as a range); "no node" if none.
inline void format_nodes(char* buf, std::size_t n, std::uint8_t base, std::uint32_t mask, std::size_t count) noexcept {
  Appender out(buf, n);
  std::size_t set = 0;
  for (std::size_t i = 0; i < count; ++i) set += (mask >> i) & 1U;
  if (set == 0) {
    out.add("%s", "no node");
    return;
  }
  out.add("%s", set == 1 ? "node" : "nodes");
  const char* sep = " ";
  for (std::size_t i = 0; i < count;) {
    if (((mask >> i) & 1U) == 0) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < count && ((mask >> (j + 1)) & 1U) != 0) ++j;
    const unsigned a = base + static_cast<unsigned>(i);
    const unsigned b = base + static_cast<unsigned>(j);
    if (j - i >= 2) out.add("%s%u-%u", sep, a, b);
    else if (j > i) out.add("%s%u, %u", sep, a, b);
    else out.add("%s%u", sep, a);
    sep = ", ";
    i = j + 1;
  }
}

}  // namespace cms::hal::canopen::detail
