// A strict JSON syntax checker (RFC 8259 grammar, no extensions) so the tests can
// say the summary is valid JSON without a JSON library.
#pragma once

#include <cctype>
#include <cstddef>
#include <string>

namespace cms::test {

class JsonCheck {
 public:
  //! Empty string when `text` is one valid JSON value; else what and where.
  static std::string validate(const std::string& text) {
    JsonCheck c(text);
    c.ws();
    if (!c.value()) return c.error_;
    c.ws();
    if (c.pos_ != text.size()) return "trailing characters at offset " + std::to_string(c.pos_);
    return {};
  }

 private:
  explicit JsonCheck(const std::string& s) : s_(s) {}

  bool fail(const char* what) {
    if (error_.empty()) error_ = std::string(what) + " at offset " + std::to_string(pos_);
    return false;
  }
  bool eof() const { return pos_ >= s_.size(); }
  char peek() const { return eof() ? '\0' : s_[pos_]; }
  void ws() {
    while (!eof() && (peek() == ' ' || peek() == '\n' || peek() == '\r' || peek() == '\t')) ++pos_;
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (s_.compare(pos_, w.size(), w) != 0) return fail("bad literal");
    pos_ += w.size();
    return true;
  }
  bool digits() {
    const std::size_t start = pos_;
    while (!eof() && std::isdigit(static_cast<unsigned char>(peek())) != 0) ++pos_;
    return pos_ > start || fail("digit expected");
  }
  bool number() {
    if (peek() == '-') ++pos_;
    if (peek() == '0') {
      ++pos_;
    } else if (!digits()) {
      return false;
    }
    if (peek() == '.') {
      ++pos_;
      if (!digits()) return false;
    }
    if (peek() == 'e' || peek() == 'E') {
      ++pos_;
      if (peek() == '+' || peek() == '-') ++pos_;
      if (!digits()) return false;
    }
    return true;
  }
  bool string() {
    if (peek() != '"') return fail("string expected");
    ++pos_;
    while (!eof()) {
      const auto c = static_cast<unsigned char>(s_[pos_++]);
      if (c == '"') return true;
      if (c < 0x20) return fail("control character in string");
      if (c == '\\') {
        const char e = peek();
        ++pos_;
        if (e == 'u') {
          for (int i = 0; i < 4; ++i, ++pos_) {
            if (std::isxdigit(static_cast<unsigned char>(peek())) == 0) return fail("bad \\u escape");
          }
        } else if (std::string("\"\\/bfnrt").find(e) == std::string::npos) {
          return fail("bad escape");
        }
      }
    }
    return fail("unterminated string");
  }
  template <class Item>
  bool sequence(char close, Item item) {
    ++pos_;
    ws();
    if (peek() == close) {
      ++pos_;
      return true;
    }
    while (true) {
      ws();
      if (!item()) return false;
      ws();
      if (peek() == close) {
        ++pos_;
        return true;
      }
      if (peek() != ',') return fail("',' expected");
      ++pos_;
    }
  }
  bool value() {
    if (++depth_ > 64) return fail("nesting too deep");
    bool ok = false;
    switch (peek()) {
      case '{':
        ok = sequence('}', [this] {
          if (!string()) return false;
          ws();
          if (peek() != ':') return fail("':' expected");
          ++pos_;
          ws();
          return value();
        });
        break;
      case '[':
        ok = sequence(']', [this] { return value(); });
        break;
      case '"':
        ok = string();
        break;
      case 't':
        ok = literal("true");
        break;
      case 'f':
        ok = literal("false");
        break;
      case 'n':
        ok = literal("null");
        break;
      default:
        ok = number();
        break;
    }
    --depth_;
    return ok;
  }

  const std::string& s_;
  std::size_t pos_ = 0;
  int depth_ = 0;
  std::string error_;
};

}  // namespace cms::test
