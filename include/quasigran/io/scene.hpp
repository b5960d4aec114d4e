#pragma once
// Scenes: plain-text files saying what to run, one `key value` per line, '#' starts a comment.
#include <map>
#include <string>
#include <vector>

namespace qg {

class Scene {
 public:
  static Scene read(const std::string& path);  // throws Error naming the file and line

  // Typed access; each key must be in `known` (checked by require_known) and is parsed on use.
  std::string text(const std::string& key, const std::string& fallback) const;
  double number(const std::string& key, double fallback) const;
  long integer(const std::string& key, long fallback) const;
  // Comma-separated lists ("1e-3,1e-4"); an absent key gives the fallback.
  std::vector<std::string> list(const std::string& key, const std::vector<std::string>& fallback) const;
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback) const;
  bool flag(const std::string& key, bool fallback) const;  // yes/no, true/false, 1/0
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  // Refuses keys outside `known`, naming the first one and its line.
  void require_known(const std::initializer_list<const char*>& known) const;
  const std::string& path() const { return path_; }
  // "FILE:LINE: 'key'", for error messages about a value that parsed but cannot be used.
  std::string where(const std::string& key) const;

 private:
  struct Entry {
    std::string value;
    int line = 0;
  };
  std::string path_;
  std::map<std::string, Entry> values_;
};

}  // namespace qg
