#include "quasigran/io/scene.hpp"

#include "quasigran/core/types.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace qg {

Scene Scene::read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open scene file '" + path + "'");
  Scene s;
  s.path_ = path;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream words(line);
    std::string key, value, extra;
    if (!(words >> key)) continue;
    if (!(words >> value))
      throw Error(path + ":" + std::to_string(number) + ": key '" + key + "' has no value");
    if (words >> extra)
      throw Error(path + ":" + std::to_string(number) + ": key '" + key + "' has more than one value");
    if (s.values_.count(key))
      throw Error(path + ":" + std::to_string(number) + ": key '" + key + "' given twice (first on line " +
                  std::to_string(s.values_[key].line) + ")");
    s.values_[key] = {value, number};
  }
  return s;
}

std::string Scene::where(const std::string& key) const {
  return path_ + ":" + std::to_string(values_.at(key).line) + ": '" + key + "'";
}

std::string Scene::text(const std::string& key, const std::string& fallback) const {
  const auto it = values_.find(key);
  return it == values_.end() ? fallback : it->second.value;
}

double Scene::number(const std::string& key, double fallback) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  const std::string& v = it->second.value;
  double x = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (ec != std::errc() || end != v.data() + v.size() || !std::isfinite(x))
    throw Error(where(key) + " is not a finite number: '" + v + "'");
  return x;
}

long Scene::integer(const std::string& key, long fallback) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  const std::string& v = it->second.value;
  long x = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (ec != std::errc() || end != v.data() + v.size())
    throw Error(where(key) + " is not an integer: '" + v + "'");
  return x;
}

std::vector<std::string> Scene::list(const std::string& key, const std::vector<std::string>& fallback) const {
  const auto it = values_.find(key);
  if (it == values_.end()) return fallback;
  std::vector<std::string> items;
  std::stringstream in(it->second.value);
  std::string item;
  while (std::getline(in, item, ','))
    if (item.empty()) throw Error(where(key) + " has an empty item in '" + it->second.value + "'");
    else items.push_back(item);
  return items;
}

std::vector<double> Scene::numbers(const std::string& key, const std::vector<double>& fallback) const {
  if (!has(key)) return fallback;
  std::vector<double> out;
  for (const auto& v : list(key, {})) {
    double x = 0;
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
    if (ec != std::errc() || end != v.data() + v.size() || !std::isfinite(x))
      throw Error(where(key) + " has an item that is not a finite number: '" + v + "'");
    out.push_back(x);
  }
  return out;
}

bool Scene::flag(const std::string& key, bool fallback) const {
  const std::string v = text(key, fallback ? "yes" : "no");
  if (v == "yes" || v == "true" || v == "1") return true;
  if (v == "no" || v == "false" || v == "0") return false;
  throw Error(where(key) + " must be yes or no, not '" + v + "'");
}

void Scene::require_known(const std::initializer_list<const char*>& known) const {
  for (const auto& [key, entry] : values_)
    if (std::none_of(known.begin(), known.end(), [&](const char* k) { return key == k; }))
      throw Error(path_ + ":" + std::to_string(entry.line) + ": unknown key '" + key + "'");
}

}  // namespace qg
