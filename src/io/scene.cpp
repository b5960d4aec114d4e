// Scenes as TOML (toml++): the file is parsed once into a flat map of typed values ("section.key"
// for the keys of a section), so that every accessor can name the key's line in its errors.
#include "quasigran/io/scene.hpp"

#include "quasigran/core/types.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>

namespace qg {

namespace {

using Type = Scene::Value::Type;

Scene::Value to_value(const toml::node& node) {
  Scene::Value v;
  v.line = static_cast<int>(node.source().begin.line);
  if (const auto* s = node.as_string()) {
    v.type = Type::String;
    v.text = s->get();
  } else if (const auto* i = node.as_integer()) {
    v.type = Type::Integer;
    v.integer = static_cast<long>(i->get());
    v.number = static_cast<double>(v.integer);
  } else if (const auto* f = node.as_floating_point()) {
    v.type = Type::Float;
    v.number = f->get();
  } else if (const auto* b = node.as_boolean()) {
    v.type = Type::Boolean;
    v.flag = b->get();
  } else if (const auto* a = node.as_array()) {
    v.type = Type::Array;
    for (const auto& item : *a) v.items.push_back(to_value(item));
  }
  return v;  // Other: a date, a time, a table inside an array
}

// Sections become "section.key"; a key's line is the key's own (its value may span lines).
void flatten(const toml::table& table, const std::string& prefix, std::map<std::string, Scene::Value>& out) {
  for (const auto& [key, node] : table) {
    const std::string name = prefix + std::string(key.str());
    if (const auto* sub = node.as_table()) {
      flatten(*sub, name + ".", out);
      continue;
    }
    Scene::Value v = to_value(node);
    v.line = static_cast<int>(key.source().begin.line);
    out[name] = std::move(v);
  }
}

// The value as a message quotes it: "the string 'fifty'", "the float 2e+06".
std::string describe(const Scene::Value& v) {
  std::ostringstream o;
  switch (v.type) {
    case Type::String: o << "the string '" << v.text << "'"; break;
    case Type::Integer: o << "the integer " << v.integer; break;
    case Type::Float: o << "the float " << v.number; break;
    case Type::Boolean: o << "the boolean " << (v.flag ? "true" : "false"); break;
    case Type::Array: o << "an array"; break;
    case Type::Other: o << "a table, date or time"; break;
  }
  return o.str();
}

// A file in the format scenes had before TOML: its first line with a key reads `key value`.
// Returns that line's number, 0 when the text does not look like one.
int old_format_line(const std::string& text) {
  static const std::regex old_line(R"(^\s*[A-Za-z_][A-Za-z0-9_]*\s+[^=\s].*$)");
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    line = line.substr(0, line.find('#'));
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    return std::regex_match(line, old_line) && line.find('=') == std::string::npos ? number : 0;
  }
  return 0;
}

}  // namespace

Scene Scene::parse(const std::string& text, const std::string& name) {
  Scene s;
  s.path_ = name;
  if (const int line = old_format_line(text))
    throw Error(name + ":" + std::to_string(line) +
                ": this is the old `key value` scene format; scenes are TOML now (key = value, strings "
                "in quotes, lists as [a, b]): convert it with scripts/scene_to_toml.py " + name +
                " (docs/reference/scenes.md)");
  try {
    flatten(toml::parse(text, name), "", s.values_);
  } catch (const toml::parse_error& e) {
    throw Error(name + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " +
                std::string(e.description()));
  }
  return s;
}

Scene Scene::read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("cannot open scene file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

const Scene::Value* Scene::find(const std::string& key) const {
  const auto it = values_.find(key);
  return it == values_.end() ? nullptr : &it->second;
}

std::string Scene::where(const std::string& key) const {
  return path_ + ":" + std::to_string(values_.at(key).line) + ": '" + key + "'";
}

namespace {
[[noreturn]] void wrong_type(const std::string& where, const char* expected, const Scene::Value& v) {
  throw Error(where + " must be " + expected + ", not " + describe(v));
}
}  // namespace

std::string Scene::text(const std::string& key, const std::string& fallback) const {
  const Value* v = find(key);
  if (!v) return fallback;
  if (v->type != Type::String) wrong_type(where(key), "a string (in quotes)", *v);
  return v->text;
}

double Scene::number(const std::string& key, double fallback) const {
  const Value* v = find(key);
  if (!v) return fallback;
  if (v->type != Type::Float && v->type != Type::Integer) wrong_type(where(key), "a number", *v);
  if (!std::isfinite(v->number)) throw Error(where(key) + " must be a finite number");
  return v->number;
}

long Scene::integer(const std::string& key, long fallback) const {
  const Value* v = find(key);
  if (!v) return fallback;
  if (v->type != Type::Integer) wrong_type(where(key), "an integer (e.g. 2000000 or 2_000_000)", *v);
  return v->integer;
}

bool Scene::flag(const std::string& key, bool fallback) const {
  const Value* v = find(key);
  if (!v) return fallback;
  if (v->type != Type::Boolean) wrong_type(where(key), "true or false", *v);
  return v->flag;
}

namespace {
// The items of a list key: the array's, or the one value given alone.
std::vector<Scene::Value> items_of(const Scene::Value& v) {
  return v.type == Type::Array ? v.items : std::vector<Scene::Value>{v};
}
}  // namespace

std::vector<std::string> Scene::list(const std::string& key, const std::vector<std::string>& fallback) const {
  const Value* v = find(key);
  if (!v) return fallback;
  std::vector<std::string> out;
  for (const auto& item : items_of(*v))
    if (item.type != Type::String) wrong_type(where(key), "an array of strings", item);
    else out.push_back(item.text);
  return out;
}

std::vector<double> Scene::numbers(const std::string& key, const std::vector<double>& fallback) const {
  const Value* v = find(key);
  if (!v) return fallback;
  std::vector<double> out;
  for (const auto& item : items_of(*v)) {
    if (item.type != Type::Float && item.type != Type::Integer) wrong_type(where(key), "an array of numbers", item);
    if (!std::isfinite(item.number)) throw Error(where(key) + " has an item that is not a finite number");
    out.push_back(item.number);
  }
  return out;
}

std::vector<long> Scene::integers(const std::string& key, const std::vector<long>& fallback) const {
  const Value* v = find(key);
  if (!v) return fallback;
  std::vector<long> out;
  for (const auto& item : items_of(*v))
    if (item.type != Type::Integer) wrong_type(where(key), "an array of integers", item);
    else out.push_back(item.integer);
  return out;
}

std::vector<bool> Scene::flags(const std::string& key, const std::vector<bool>& fallback) const {
  const Value* v = find(key);
  if (!v) return fallback;
  std::vector<bool> out;
  for (const auto& item : items_of(*v))
    if (item.type != Type::Boolean) wrong_type(where(key), "an array of true/false", item);
    else out.push_back(item.flag);
  return out;
}

void Scene::require_known(const std::initializer_list<const char*>& known) const {
  // Reported in file order, so that the message names the first unknown key.
  const std::pair<const std::string, Value>* first = nullptr;
  for (const auto& entry : values_)
    if (std::none_of(known.begin(), known.end(), [&](const char* k) { return entry.first == k; }))
      if (!first || entry.second.line < first->second.line) first = &entry;
  if (first) throw Error(path_ + ":" + std::to_string(first->second.line) + ": unknown key '" + first->first + "'");
}

}  // namespace qg
