// The key file and the HMAC of the v2 stream. The cryptography is libsodium's; this file
// only decides what a usable key file is and which bytes the tag covers.
#include "rt/udp_auth.hpp"

#include "text_cat.hpp"

#include <sodium.h>

#include <cerrno>
#include <cstdio>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace cms::app {
namespace {

static_assert(crypto_auth_hmacsha256_BYTES == core::kRefV2TagSize, "the v2 tag is one HMAC-SHA-256");
static_assert(crypto_auth_hmacsha256_KEYBYTES == core::kRefV2KeySize, "the v2 key is one HMAC-SHA-256 key");

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool is_space(char c) noexcept { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

std::string mode_text(mode_t m) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", static_cast<unsigned>(m & 07777));
  return buf;
}

}  // namespace

bool crypto_start() noexcept { return sodium_init() >= 0; }

Outcome<StreamKey> parse_stream_key(std::string_view text, const std::string& where) {
  const std::string expected = "expected 64 hex digits (32 bytes, e.g. from: openssl rand -hex 32)";
  std::size_t end = text.size();
  while (end > 0 && is_space(text[end - 1])) --end;
  const std::string_view digits = text.substr(0, end);
  if (digits.size() != 2 * core::kRefV2KeySize) {
    return fail(cat(where, ": holds ", std::to_string(digits.size()), " characters (trailing whitespace aside), ",
                    expected));
  }
  StreamKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) {
    const int hi = hex_value(digits[2 * i]);
    const int lo = hex_value(digits[2 * i + 1]);
    if (hi < 0 || lo < 0) {
      const std::size_t at = 2 * i + (hi < 0 ? 1 : 2);
      return fail(cat(where, ": character ", std::to_string(at), " is not a hex digit, ", expected));
    }
    k.bytes[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  return k;
}

Outcome<StreamKey> load_stream_key(const std::string& path) {
  const std::string where = cat("stream key file '", path, "'");
  if (!crypto_start()) return fail(cat(where, ": libsodium failed to start, expected a working crypto library"));
  // The mode is checked on the open descriptor, so the file judged is the file read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) {
    return fail(cat(where, ": cannot open: ", std::system_category().message(errno),
                    ", expected a readable file of 64 hex digits"));
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    return fail(cat(where, ": not a regular file, expected a file of 64 hex digits"));
  }
  if ((st.st_mode & 077) != 0) {
    ::close(fd);
    return fail(cat(where, ": mode ", mode_text(st.st_mode),
                    " lets group or others access the key, expected 0600 or stricter (chmod 600 '", path, "')"));
  }
  // A key file is tiny: more than this is not one, whatever it holds.
  char buf[256];
  std::size_t n = 0;
  while (n < sizeof buf) {
    const ssize_t r = ::read(fd, buf + n, sizeof buf - n);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      const int err = errno;
      ::close(fd);
      return fail(cat(where, ": cannot read: ", std::system_category().message(err)));
    }
    if (r == 0) break;
    n += static_cast<std::size_t>(r);
  }
  ::close(fd);
  Outcome<StreamKey> key = parse_stream_key(std::string_view(buf, n), where);
  sodium_memzero(buf, sizeof buf);
  return key;
}

void sign_datagram_v2(const core::RefDatagram& d, std::uint64_t wall_time_ns, const StreamKey& key,
                      std::span<std::uint8_t, core::kRefV2DatagramSize> out) noexcept {
  core::encode_datagram_v2_body(d, wall_time_ns, out);
  crypto_auth_hmacsha256(out.data() + core::kRefV2OffTag, out.data(), core::kRefV2OffTag, key.bytes.data());
}

bool tag_valid(std::span<const std::uint8_t, core::kRefV2DatagramSize> bytes, const StreamKey& key) noexcept {
  std::array<std::uint8_t, core::kRefV2TagSize> mac{};
  crypto_auth_hmacsha256(mac.data(), bytes.data(), core::kRefV2OffTag, key.bytes.data());
  const bool ok = crypto_verify_32(mac.data(), bytes.data() + core::kRefV2OffTag) == 0;
  // The right tag for the attacker's own bytes would be a forgery: leave none on the stack.
  sodium_memzero(mac.data(), mac.size());
  return ok;
}

}  // namespace cms::app
