#include "scene/table_reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>

#include "core/error.h"

namespace partsim {
namespace {

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

std::string nearest(const std::string& key, const std::vector<std::string>& known) {
  if (key.size() > 64) return {};  // no typo of a known name (and no edit distance of a 1 MB key)
  std::string best;
  std::size_t bestD = std::numeric_limits<std::size_t>::max();
  for (const auto& k : known) {
    const std::size_t d = editDistance(key, k);
    if (d < bestD) bestD = d, best = k;
  }
  // Suggest only plausible typos: at most a third of the word (and at least 2 edits) away.
  return bestD <= std::max<std::size_t>(2, key.size() / 3) ? best : std::string();
}

std::string keyForMessage(const std::string& key) {
  const bool plain =
      !key.empty() && key.size() <= 64 && std::all_of(key.begin(), key.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
      });
  return plain ? key : quoteForMessage(key);
}

std::string describe(const toml::node& n) {
  std::ostringstream s;
  switch (n.type()) {
    case toml::node_type::string:
      s << "the string " << quoteForMessage(n.as_string()->get());
      break;
    case toml::node_type::integer:
      s << "the integer " << n.as_integer()->get();
      break;
    case toml::node_type::floating_point:
      s << "the number " << n.as_floating_point()->get();
      break;
    case toml::node_type::boolean:
      s << (n.as_boolean()->get() ? "true" : "false");
      break;
    case toml::node_type::array:
      s << "an array of " << n.as_array()->size();
      break;
    case toml::node_type::table:
      s << "a table";
      break;
    default:
      s << "a date/time";
      break;
  }
  return s.str();
}

std::string joinNames(const std::vector<std::string>& names, const std::string& sep) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : sep) + n;
  return list;
}

std::string expectedOneOf(const std::vector<std::string>& choices, const std::string& got,
                          const std::string& alternatives) {
  const std::string near = nearest(got, choices);
  return "expected one of " + joinNames(choices) + alternatives + ", got " + quoteForMessage(got) +
         (near.empty() ? "" : " (did you mean \"" + near + "\"?)");
}

void TableReader::fail(const toml::source_region& at, const std::string& key,
                       const std::string& msg) const {
  std::ostringstream s;
  s << file_ << ":" << at.begin.line << ":" << at.begin.column << ": " << where_ << " " << key
    << ": " << msg;
  throw InputError(s.str());
}

void TableReader::failTable(const std::string& msg) const {
  std::ostringstream s;
  s << file_ << ":" << t_.source().begin.line << ":" << t_.source().begin.column << ": " << where_
    << ": " << msg;
  throw InputError(s.str());
}

const toml::node* TableReader::node(const std::string& key) {
  known_.push_back(key);
  return t_.get(key);
}

double TableReader::number(const toml::node& n, const std::string& key,
                           const char* expected) const {
  std::optional<double> v;
  if (n.is_floating_point()) v = n.as_floating_point()->get();
  if (n.is_integer()) v = static_cast<double>(n.as_integer()->get());
  if (!v) fail(n.source(), key, std::string("expected ") + expected + ", got " + describe(n));
  if (!std::isfinite(*v))
    fail(n.source(), key,
         std::string("expected ") + expected + ", got " + describe(n) +
             " (NaN and infinity are not allowed)");
  return *v;
}

double TableReader::real(const std::string& key, double def, double lo, double hi,
                         const char* expected, bool loOpen) {
  const toml::node* n = node(key);
  if (!n) return def;
  const double v = number(*n, key, expected);
  if (v < lo || v > hi || (loOpen && v == lo)) {
    std::ostringstream s;
    s << "expected " << expected << ", got " << v;
    fail(n->source(), key, s.str());
  }
  return v;
}

long long TableReader::integer(const std::string& key, long long def, long long lo, long long hi,
                               const char* expected) {
  const toml::node* n = node(key);
  if (!n) return def;
  if (!n->is_integer())
    fail(n->source(), key, std::string("expected ") + expected + ", got " + describe(*n));
  const long long v = n->as_integer()->get();
  if (v < lo || v > hi) {
    std::ostringstream s;
    s << "expected " << expected << ", got " << v;
    fail(n->source(), key, s.str());
  }
  return v;
}

bool TableReader::boolean(const std::string& key, bool def) {
  const toml::node* n = node(key);
  if (!n) return def;
  if (!n->is_boolean()) fail(n->source(), key, "expected true or false, got " + describe(*n));
  return n->as_boolean()->get();
}

std::string TableReader::string(const std::string& key, const std::string& def,
                                const std::vector<std::string>& choices) {
  const toml::node* n = node(key);
  if (!n) return def;
  if (!n->is_string()) fail(n->source(), key, "expected a string, got " + describe(*n));
  std::string v = n->as_string()->get();
  if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end())
    fail(n->source(), key, expectedOneOf(choices, v));
  return v;
}

std::array<double, 3> TableReader::vec3(const toml::node& n, const std::string& key,
                                        const char* expected) {
  const toml::array* a = n.as_array();
  if (!a || a->size() != 3)
    fail(n.source(), key, std::string("expected ") + expected + ", got " + describe(n));
  std::array<double, 3> v{};
  for (std::size_t i = 0; i < 3; ++i) v[i] = number(*a->get(i), key, expected);
  return v;
}

std::array<double, 3> TableReader::vec3(const std::string& key, std::array<double, 3> def,
                                        const char* expected) {
  const toml::node* n = node(key);
  return n ? vec3(*n, key, expected) : def;
}

std::array<double, 3> TableReader::direction(const std::string& key, std::array<double, 3> def) {
  const toml::node* n = node(key);
  if (!n) return def;
  auto v = vec3(*n, key, "a non-zero direction [x, y, z]");
  const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (len < 1e-12)
    fail(n->source(), key, "expected a non-zero direction, got a zero-length vector");
  for (auto& c : v) c /= len;
  return v;
}

std::array<float, 3> TableReader::color(const toml::node& n, const std::string& key) {
  const auto v = vec3(n, key, "a colour [r, g, b] with components in [0, 1]");
  for (double c : v)
    if (c < 0.0 || c > 1.0)
      fail(n.source(), key, "expected colour components in [0, 1], got " + std::to_string(c));
  return {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
}

std::array<float, 3> TableReader::color(const std::string& key, std::array<float, 3> def) {
  const toml::node* n = node(key);
  return n ? color(*n, key) : def;
}

std::vector<std::array<float, 3>> TableReader::colorList(const std::string& key) {
  const toml::node* n = node(key);
  if (!n) return {};
  const toml::array* a = n->as_array();
  if (!a || a->empty())
    fail(n->source(), key,
         "expected a non-empty array of colours [[r, g, b], ...], got " + describe(*n));
  std::vector<std::array<float, 3>> out;
  for (const auto& e : *a) out.push_back(color(e, key));
  return out;
}

void TableReader::finish() const {
  for (const auto& [k, v] : t_) {
    const std::string key(k.str());
    if (std::find(known_.begin(), known_.end(), key) != known_.end()) continue;
    const std::string near = nearest(key, known_);
    fail(k.source(), keyForMessage(key),
         "unknown key" + (near.empty() ? std::string() : "; did you mean '" + near + "'?"));
  }
}

}  // namespace partsim
