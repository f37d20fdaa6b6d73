// Reads a run log (or any numeric CSV with a header) back into columns by name,
// so tests check the file a user would get, not the simulator's memory.
#pragma once

#include <cstdlib>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace cms::test {

class LogTable {
 public:
  static LogTable parse(const std::string& text) {
    LogTable t;
    std::vector<std::string> lines;
    for (std::size_t pos = 0; pos < text.size();) {
      std::size_t nl = text.find('\n', pos);
      if (nl == std::string::npos) nl = text.size();
      lines.push_back(text.substr(pos, nl - pos));
      pos = nl + 1;
    }
    if (lines.empty()) throw std::runtime_error("log: no header");
    t.names_ = split(lines[0]);
    for (std::size_t i = 0; i < t.names_.size(); ++i) t.index_[t.names_[i]] = i;
    t.cols_.assign(t.names_.size(), {});
    for (std::size_t li = 1; li < lines.size(); ++li) {
      const std::string& line = lines[li];
      const std::vector<std::string> f = split(line);
      if (f.size() != t.names_.size()) throw std::runtime_error("log: row with a wrong field count: " + line);
      for (std::size_t i = 0; i < f.size(); ++i) {
        char* end = nullptr;
        const double v = std::strtod(f[i].c_str(), &end);
        if (end == f[i].c_str() || *end != '\0') throw std::runtime_error("log: not a number: " + f[i]);
        t.cols_[i].push_back(v);
      }
    }
    return t;
  }

  const std::vector<std::string>& names() const { return names_; }
  std::size_t rows() const { return cols_.empty() ? 0 : cols_[0].size(); }
  bool has(const std::string& name) const { return index_.count(name) != 0; }
  const std::vector<double>& col(const std::string& name) const {
    const auto it = index_.find(name);
    if (it == index_.end()) throw std::runtime_error("log: no column " + name);
    return cols_[it->second];
  }

 private:
  static std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::string cur;
    for (const char c : line) {
      if (c == ',') {
        out.push_back(cur);
        cur.clear();
      } else if (c != '\r') {
        cur += c;
      }
    }
    out.push_back(cur);
    return out;
  }

  std::vector<std::string> names_;
  std::map<std::string, std::size_t> index_;
  std::vector<std::vector<double>> cols_;
};

}  // namespace cms::test
