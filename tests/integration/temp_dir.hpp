// A private scratch directory per test, removed afterwards, so integration tests
// can write real files (logs, references) without clashing when run in parallel.
#pragma once

#include <atomic>
#include <filesystem>
#include <cstdio>
#include <string>
#include <system_error>

#include <unistd.h>

namespace cms::test {

class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    static std::atomic<int> counter{0};
    path_ = std::filesystem::temp_directory_path() /
            ("cms-ik-it-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

  //! Write `text` to `name` inside the directory; returns the full path.
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = file(name);
    if (std::FILE* f = std::fopen(p.c_str(), "wb")) {
      std::fwrite(text.data(), 1, text.size(), f);
      std::fclose(f);
    }
    return p;
  }

 private:
  std::filesystem::path path_;
};

//! Whole file as bytes ("" if unreadable). stdio, as GCC 12's -Wnull-dereference
//! misfires inside <streambuf> at -O3.
inline std::string read_file(const std::string& path) {
  std::string text;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    char buf[65536];
    std::size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    std::fclose(f);
  }
  return text;
}

}  // namespace cms::test
