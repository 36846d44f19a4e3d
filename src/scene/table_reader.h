// table_reader.h — reading one TOML table of a scene file (internal to scene/; toml++).
// Each get*() records the key as known, checks type and range, and reports
// "file:line:column: [table] key: expected ..., got ...". After a table is read, finish()
// makes any key left unread an error with the nearest known name suggested.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "scene/toml.h"

namespace partsim {

// The nearest of `known` to `key` when it is a plausible typo; empty otherwise.
std::string nearest(const std::string& key, const std::vector<std::string>& known);
// A key as a message shows it: as it is when it is a plain bare key of at most 64 bytes,
// else quoted and escaped (quoteForMessage).
std::string keyForMessage(const std::string& key);
// "the string \"x\"", "the integer 3", "an array of 2", ...: what a value is, for messages.
std::string describe(const toml::node& n);
// The names with `sep` between them: "a | b | c".
std::string joinNames(const std::vector<std::string>& names, const std::string& sep = " | ");
// "expected one of a | b | c<alternatives>, got \"v\"", plus " (did you mean \"w\"?)" when
// `got` is a plausible typo of one of `choices`.
std::string expectedOneOf(const std::vector<std::string>& choices, const std::string& got,
                          const std::string& alternatives = "");

class TableReader {
 public:
  TableReader(const toml::table& t, std::string file, std::string where)
      : t_(t), file_(std::move(file)), where_(std::move(where)) {}

  // Throw InputError "file:line:column: <where> key: msg" (at `at`) or "...: <where>: msg"
  // (at the table).
  [[noreturn]] void fail(const toml::source_region& at, const std::string& key,
                         const std::string& msg) const;
  [[noreturn]] void failTable(const std::string& msg) const;

  // The value of `key` (nullptr when absent), recording the key as known.
  const toml::node* node(const std::string& key);
  bool has(const std::string& key) const { return t_.contains(key); }

  // A finite number (integer or float); `expected` describes it in messages.
  double number(const toml::node& n, const std::string& key, const char* expected) const;
  // A number in [lo, hi] (open at lo when loOpen).
  double real(const std::string& key, double def, double lo, double hi, const char* expected,
              bool loOpen = false);
  long long integer(const std::string& key, long long def, long long lo, long long hi,
                    const char* expected);
  bool boolean(const std::string& key, bool def);
  // A string, one of `choices` unless that is empty.
  std::string string(const std::string& key, const std::string& def,
                     const std::vector<std::string>& choices = {});
  std::array<double, 3> vec3(const toml::node& n, const std::string& key, const char* expected);
  std::array<double, 3> vec3(const std::string& key, std::array<double, 3> def,
                             const char* expected = "an array of 3 numbers");
  // A non-zero vector, returned normalised.
  std::array<double, 3> direction(const std::string& key, std::array<double, 3> def);
  std::array<float, 3> color(const toml::node& n, const std::string& key);
  std::array<float, 3> color(const std::string& key, std::array<float, 3> def);
  std::vector<std::array<float, 3>> colorList(const std::string& key);

  // Unknown keys: an error naming the nearest known one.
  void finish() const;

  const toml::table& table() const { return t_; }
  const std::string& file() const { return file_; }
  // The keys read so far, in order.
  const std::vector<std::string>& known() const { return known_; }

 private:
  const toml::table& t_;
  std::string file_, where_;
  std::vector<std::string> known_;
};

}  // namespace partsim
