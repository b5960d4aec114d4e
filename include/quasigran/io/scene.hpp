#pragma once
// Scenes: TOML files saying what to run (docs/reference/scenes.md). Typed values (numbers,
// integers, booleans, strings), lists as TOML arrays, sections ([static], [md]) whose keys are
// named "section.key" here. Every accessor checks the value's type and names the file, the line,
// the key and the type it expected when the value has another one.
#include <cstdint>
#include <initializer_list>
#include <map>
#include <string>
#include <vector>

namespace qg {

class Scene {
 public:
  // Throws Error naming the file and line: not TOML (a file in the old `key value` format gets
  // an error saying how to convert it), a key given twice, ...
  static Scene read(const std::string& path);
  // The same from text; `name` stands for the file in messages (tests, Python).
  static Scene parse(const std::string& text, const std::string& name);

  // Typed access; an absent key gives the fallback. number() takes an integer or a float;
  // integer() an integer only; flag() a boolean; text() a string.
  std::string text(const std::string& key, const std::string& fallback) const;
  double number(const std::string& key, double fallback) const;
  long integer(const std::string& key, long fallback) const;
  bool flag(const std::string& key, bool fallback) const;
  // Lists: a TOML array of the item type, or one item alone (inertia = 1e-3 is [1e-3]).
  std::vector<std::string> list(const std::string& key, const std::vector<std::string>& fallback) const;
  std::vector<double> numbers(const std::string& key, const std::vector<double>& fallback) const;
  std::vector<long> integers(const std::string& key, const std::vector<long>& fallback) const;
  std::vector<bool> flags(const std::string& key, const std::vector<bool>& fallback) const;
  bool has(const std::string& key) const { return values_.count(key) != 0; }
  // Refuses keys outside `known` ("q_max", "static.q_max"), naming the first one and its line.
  void require_known(const std::initializer_list<const char*>& known) const;
  const std::string& path() const { return path_; }
  // "FILE:LINE: 'key'", for error messages about a value that parsed but cannot be used.
  std::string where(const std::string& key) const;

  // One value of the file, as read (the TOML types a scene uses).
  struct Value {
    enum class Type { String, Integer, Float, Boolean, Array, Other };
    Type type = Type::Other;
    std::string text;
    long integer = 0;
    double number = 0;
    bool flag = false;
    std::vector<Value> items;  // Array
    int line = 0;
  };

 private:
  const Value* find(const std::string& key) const;
  std::string path_;
  std::map<std::string, Value> values_;  // keys of sections as "section.key"
};

}  // namespace qg
