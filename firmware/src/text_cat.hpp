// String building for messages: cat("a", s, "b") appends the parts in order.
// Used instead of chains of operator+, on which GCC 12 raises false -Wrestrict errors.
#pragma once

#include <string>
#include <string_view>

namespace cms::app {

template <class... Parts>
std::string cat(const Parts&... parts) {
  std::string out;
  out.reserve((std::string_view(parts).size() + ... + 0));
  (out.append(std::string_view(parts)), ...);
  return out;
}

}  // namespace cms::app
