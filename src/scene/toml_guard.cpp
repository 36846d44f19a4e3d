// toml_guard.cpp — the scan of toml_guard.h: one pass over the bytes (size, lines, UTF-8),
// then a recursive-descent pass over TOML's structure, whose recursion is bounded by
// TomlLimits::kMaxNesting before it recurses.
#include "scene/toml_guard.h"

#include <cstdint>

#include "core/error.h"
#include "core/utf8.h"
#include "scene/toml_scalar.h"

namespace partsim {
namespace {

bool isBareKeyChar(char c) {  // TOML 1.0: A-Z a-z 0-9 _ -
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}

// What a number, boolean, date or time is made of (and the space inside "1979-05-27 07:32").
bool isScalarChar(char c) {
  return isBareKeyChar(c) || c == '+' || c == '.' || c == ':' || c == ' ';
}

// toml++'s is_value_terminator for ASCII: what ends a number, date or boolean.
bool endsAValue(char c) {
  return c == ' ' || c == '\t' || (c >= '\n' && c <= '\r') || c == ',' || c == ']' || c == '}' ||
         c == '#';
}

std::string mib(std::size_t bytes) { return std::to_string(bytes >> 20) + " MiB"; }

class Scanner {
 public:
  Scanner(std::string_view text, const std::string& path) : s_(text), path_(path) {}

  TomlGuardResult run() {
    checkBytes();
    if (s_.substr(0, 3) == "\xEF\xBB\xBF") i_ = 3;  // a byte order mark, which toml++ skips
    while (!stopped_ && !eof()) expression();
    return {!stopped_, i_};
  }

 private:
  // ---- positions and outcomes ----
  bool eof() const { return i_ >= s_.size(); }
  char peek(std::size_t k = 0) const { return i_ + k < s_.size() ? s_[i_ + k] : '\0'; }
  bool atNewline() const { return peek() == '\n' || (peek() == '\r' && peek(1) == '\n'); }

  // "path:line:column: msg" at byte `at` (the column counts characters, as toml++ does).
  [[noreturn]] void reject(std::size_t at, const std::string& msg) const {
    std::size_t line = 1, lineStart = 0;
    for (std::size_t k = 0; k < at && k < s_.size(); ++k)
      if (s_[k] == '\n') ++line, lineStart = k + 1;
    std::size_t column = 1;
    for (std::size_t k = lineStart; k < at && k < s_.size(); ++k)
      column += (static_cast<unsigned char>(s_[k]) & 0xC0u) != 0x80u;
    throw InputError(path_ + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " +
                     msg);
  }
  // The scan ends at i_; toml++ reports the error here. But where a value may start, toml++
  // first reads on to the end of the token (to a blank, newline, ',', ']', '}' or '#'),
  // asking is_whitespace() of every character: a non-ASCII one there reaches the defect of
  // multiLineEscape(). Refused instead (a fuzzer finding: `name =6"sphere"` + U+0289).
  void stop() {
    for (std::size_t k = i_; k < s_.size(); ++k) {
      const char c = s_[k];
      if (static_cast<unsigned char>(c) >= 0x80)
        reject(k,
               "a non-ASCII character outside a string or comment (TOML allows them only inside "
               "quotes and after #)");
      if (endsAValue(c)) break;
    }
    stopped_ = true;
  }
  // The text breaks TOML's grammar at i_: refused here when toml++ would not say so cleanly
  // (a non-ASCII byte; anything where a key must start), else left to toml++.
  void unexpected(bool keyHere) {
    if (eof()) return stop();
    if (static_cast<unsigned char>(peek()) >= 0x80)
      reject(i_,
             "a non-ASCII character outside a string or comment (TOML allows them only inside "
             "quotes and after #)");
    if (keyHere)
      reject(i_, "expected a key here (letters, digits, '_', '-', or a quoted key), got " +
                     quoteForMessage(s_.substr(i_, 1)));
    stop();
  }

  // ---- pass 1: the bytes ----
  void checkBytes() const {
    if (s_.size() > TomlLimits::kMaxFileBytes)
      reject(0, "the file is " + std::to_string(s_.size()) + " bytes, more than the limit of " +
                    mib(TomlLimits::kMaxFileBytes) + " for a scene file");
    std::size_t lineStart = 0;
    for (std::size_t k = 0; k < s_.size();) {
      const std::size_t n = utf8SequenceLength(s_, k);
      if (n == 0)
        reject(k, "the file is not valid UTF-8 here (byte 0x" + hexByte(s_[k]) +
                      "); TOML files are UTF-8");
      if (s_[k] == '\n') lineStart = k + 1;
      k += n;
      if (k - lineStart > TomlLimits::kMaxLineBytes)
        reject(lineStart, "this line is longer than the limit of " +
                              mib(TomlLimits::kMaxLineBytes) + " for a line of a scene file");
    }
  }
  static std::string hexByte(char c) {
    static const char* const hex = "0123456789ABCDEF";
    const auto b = static_cast<unsigned char>(c);
    return {hex[b >> 4], hex[b & 0xFu]};
  }

  // ---- pass 2: the structure ----
  void skipBlanks() {
    while (peek() == ' ' || peek() == '\t') ++i_;
  }
  void skipComment() {
    while (!eof() && peek() != '\n') ++i_;
  }
  // Blanks, newlines and comments: what may stand between the values of an array.
  void skipArraySpace() {
    for (;;) {
      skipBlanks();
      if (peek() == '#') skipComment();
      if (!atNewline()) return;
      i_ += peek() == '\r' ? 2 : 1;
    }
  }

  // One line's worth: blank, a comment, a [table] / [[array of tables]], or key = value.
  void expression() {
    skipBlanks();
    if (eof()) return;
    if (atNewline()) {
      i_ += peek() == '\r' ? 2 : 1;
      return;
    }
    if (peek() == '#') return skipComment();
    if (peek() == '[')
      header();
    else
      keyValue(0);
    if (stopped_) return;
    skipBlanks();  // the rest of the line: nothing, or a comment
    if (peek() == '#') skipComment();
    if (eof()) return;
    if (!atNewline()) return unexpected(false);
    i_ += peek() == '\r' ? 2 : 1;
  }

  void header() {
    ++i_;  // '['
    const bool arrayOfTables = peek() == '[';
    if (arrayOfTables) ++i_;
    skipBlanks();
    // "[]" and "[ [x]]": toml++ says why. "[[[x]]" goes to key(), which refuses it (toml++
    // 3.3.0 would call parse_key at the third '[' and fail its assertion: a fuzzer finding).
    if (peek() == ']' || (peek() == '[' && !arrayOfTables)) return stop();
    key();
    if (stopped_) return;
    skipBlanks();
    for (int k = arrayOfTables ? 2 : 1; k > 0; --k, ++i_)
      if (peek() != ']') return unexpected(false);
  }

  // key = value (at the top level, or in an inline table at nesting `depth`).
  void keyValue(int depth) {
    key();
    if (stopped_) return;
    skipBlanks();
    if (peek() != '=') return unexpected(false);
    ++i_;
    skipBlanks();
    value(depth);
  }

  // A key: simple keys (bare or quoted) joined by dots, at most kMaxKeyParts of them.
  void key() {
    const std::size_t start = i_;
    for (int parts = 1;; ++parts) {
      skipBlanks();
      if (parts > TomlLimits::kMaxKeyParts)
        reject(start, "a dotted key or table name of more than " +
                          std::to_string(TomlLimits::kMaxKeyParts) +
                          " parts (a scene's keys have at most 2: [table] key, or table.key)");
      const char c = peek();
      if (c == '"' || c == '\'') {
        // A multi-line string as a key: toml++ reads the whole string before it says that
        // keys cannot be multi-line, so string() checks it first (a fuzzer finding).
        if (peek(1) == c && peek(2) == c) {
          if (string(c)) stop();
          return;
        }
        if (!string(c)) return;
      } else if (isBareKeyChar(c)) {
        while (isBareKeyChar(peek())) ++i_;
      } else {
        return unexpected(true);
      }
      skipBlanks();
      if (peek() != '.') return;
      ++i_;
    }
  }

  // A value at nesting `depth` (the arrays and inline tables around it).
  void value(int depth) {
    const char c = peek();
    if (c == '"' || c == '\'') {
      string(c);
      return;
    }
    if (c == '[' || c == '{') {
      if (depth >= TomlLimits::kMaxNesting)
        reject(i_, "arrays and inline tables nested more than " +
                       std::to_string(TomlLimits::kMaxNesting) + " deep");
      return c == '[' ? array(depth + 1) : inlineTable(depth + 1);
    }
    scalar();
  }

  // A number, boolean, date or time: it must follow TOML's grammar (toml_scalar.h) and end
  // where a value ends. toml++ 3.3.0 reads a malformed one up to the next value terminator
  // and some of those into its internal assertions (fuzzer findings: "1979-05-27 0 }",
  // "1979-05-27T\"speed\"07:32:00Z"), so they are refused here; its range checks stay its own.
  void scalar() {
    const std::size_t start = i_;
    while (isScalarChar(peek())) ++i_;
    if (i_ == start) return unexpected(false);
    std::size_t end = i_;
    while (end > start && s_[end - 1] == ' ') --end;  // the blanks after it
    if (!eof() && !endsAValue(peek())) {
      if (static_cast<unsigned char>(peek()) >= 0x80) return unexpected(false);
      reject(i_, "expected the end of the value " +
                     quoteForMessage(s_.substr(start, end - start), 40) + ", got " +
                     quoteForMessage(s_.substr(i_, 1)));
    }
    if (!isTomlScalar(s_.substr(start, end - start)))
      reject(start, "not a TOML number, boolean, date or time: " +
                        quoteForMessage(s_.substr(start, end - start), 40));
  }

  // After an element of an array or inline table: ',' (true: another element follows) or
  // `close` (false: done). Anything else stops the scan (false).
  bool separator(char close) {
    const char c = peek();
    if (c == ',' || c == close) ++i_;
    if (c != ',' && c != close) unexpected(false);
    return c == ',';
  }
  bool at(char c) {  // consumes `c` when it is next
    if (peek() != c) return false;
    ++i_;
    return true;
  }

  void array(int depth) {
    ++i_;  // '['
    do {
      skipArraySpace();
      if (at(']')) return;  // empty, or after a trailing comma
      // toml++ 3.3.0 calls parse_value at a '}' here and fails its assertion that a value
      // does not start with a terminator (a fuzzer finding: "[1, 0, }  0]").
      if (peek() == '}') reject(i_, "expected a value or ']' in the array, got '}'");
      value(depth);
      if (stopped_) return;
      skipArraySpace();
    } while (separator(']'));
  }

  // { key = value, ... } on one line (TOML 1.0: no newline, no trailing comma).
  void inlineTable(int depth) {
    ++i_;  // '{'
    skipBlanks();
    if (at('}')) return;
    do {
      skipBlanks();
      keyValue(depth);
      if (stopped_) return;
      skipBlanks();
    } while (separator('}'));
  }

  // A string opened by `q` (" or '), one-line or multi-line; false when the scan stopped.
  // Escapes are skipped, not checked (toml++ checks them): '\' and the byte after it.
  bool string(char q) {
    const bool multiLine = peek(1) == q && peek(2) == q;
    i_ += multiLine ? 3 : 1;
    for (;;) {
      if (eof() || (!multiLine && (peek() == '\n' || peek() == '\r'))) {
        stop();
        return false;
      }
      const char c = peek();
      if (q == '"' && c == '\\') {
        if (multiLine) multiLineEscape();
        i_ += 2;
        continue;
      }
      if (c != q) {
        ++i_;
        continue;
      }
      if (!multiLine) {
        ++i_;
        return true;
      }
      // Multi-line: ends at a run of 3 to 5 quotes (up to 2 of them belong to the string).
      std::size_t run = 1;
      while (peek(run) == q) ++run;
      if (run < 3) {
        i_ += run;
        continue;
      }
      if (run > 5) {
        stop();
        return false;
      }
      i_ += run;
      return true;
    }
  }

  // At a '\\' in a multi-line basic string. toml++ 3.3.0 asks is_whitespace() of the
  // character after it, and, after a line-ending backslash (only blanks to the end of the
  // line), of the first character after the blanks and newlines that follow; for the code
  // points of kUnreachableSpace that question reaches TOML_UNREACHABLE (its generated table of
  // Unicode whitespace is incomplete: found by asking it of every code point). Escaping a
  // non-ASCII character is invalid TOML; the second case is valid TOML that toml++ 3.3.0
  // cannot read, refused with the way round it.
  void multiLineEscape() const {
    std::size_t k = i_ + 1;
    if (k < s_.size() && static_cast<unsigned char>(s_[k]) >= 0x80)
      reject(k, "an escape of a non-ASCII character (\\" +
                    std::string(s_.substr(k, utf8SequenceLength(s_, k))) +
                    "): TOML's escapes are \\b \\t \\n \\f \\r \\\" \\\\ \\uXXXX \\UXXXXXXXX");
    while (k < s_.size() && isTomlPlusPlusSpace(k)) k += utf8SequenceLength(s_, k);
    if (k > i_ + 1 && k < s_.size() && reachesUnreachableSpace(k))
      reject(k, "toml++ 3.3.0 cannot read the character " + quoteForMessage(s_.substr(k, 4), 4) +
                    " right after a line-ending backslash (its whitespace table reaches "
                    "unreachable code): write it as \\u" +
                    hexCodePoint(codePointAt(k)) + " or put another character before it");
  }
  // The code point of the (valid) UTF-8 character at k.
  std::uint32_t codePointAt(std::size_t k) const {
    const std::size_t n = utf8SequenceLength(s_, k);
    const auto b = [&](std::size_t j) { return static_cast<unsigned char>(s_[k + j]); };
    if (n <= 1) return b(0);
    std::uint32_t c = b(0) & (0x7Fu >> n);
    for (std::size_t j = 1; j < n; ++j) c = (c << 6) | (b(j) & 0x3Fu);
    return c;
  }
  // What toml++ 3.3.0 skips there as whitespace: blanks, newlines, and its Unicode spaces.
  bool isTomlPlusPlusSpace(std::size_t k) const {
    const char b = s_[k];
    if (b == ' ' || b == '\t' || b == '\r' || b == '\n') return true;
    if (static_cast<unsigned char>(b) < 0x80) return false;
    const std::uint32_t c = codePointAt(k);
    return c == 0x00A0 || c == 0x1680 || c == 0x180E || (c >= 0x2000 && c <= 0x200B) ||
           c == 0x202F || c == 0x205F || c == 0x2060 || c == 0x3000 || c == 0xFEFF;
  }
  bool reachesUnreachableSpace(std::size_t k) const {
    static constexpr std::uint32_t kUnreachableSpace[][2] = {
        {0x00A1, 0x0499}, {0x2C5E, 0x2FFF}, {0x3001, 0x3057}, {0xFB26, 0xFEFE}};
    if (static_cast<unsigned char>(s_[k]) < 0x80) return false;
    const std::uint32_t c = codePointAt(k);
    for (const auto& r : kUnreachableSpace)
      if (c >= r[0] && c <= r[1]) return true;
    return false;
  }
  static std::string hexCodePoint(std::uint32_t c) {
    static const char* const hex = "0123456789ABCDEF";
    std::string h;
    for (int shift = 12; shift >= 0; shift -= 4) h += hex[(c >> shift) & 0xFu];
    return h;
  }

  std::string_view s_;
  const std::string& path_;
  std::size_t i_ = 0;
  bool stopped_ = false;
};

}  // namespace

TomlGuardResult guardTomlText(std::string_view text, const std::string& path) {
  return Scanner(text, path).run();
}

}  // namespace partsim
