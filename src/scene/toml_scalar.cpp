// toml_scalar.cpp — TOML 1.0's grammar of numbers, booleans, dates and times (toml_scalar.h),
// as a small recursive-descent reader over the token: each function consumes its rule at the
// front of `s` and returns false (leaving `s` anywhere) when the text does not match it.
#include "scene/toml_scalar.h"

namespace partsim {
namespace {

bool digit(char c) { return c >= '0' && c <= '9'; }
bool hexDigit(char c) { return digit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }
bool octDigit(char c) { return c >= '0' && c <= '7'; }
bool binDigit(char c) { return c == '0' || c == '1'; }

bool take(std::string_view& s, char c) {
  if (s.empty() || s.front() != c) return false;
  s.remove_prefix(1);
  return true;
}

// 1*(d) with single '_' between digits: DIGIT *( DIGIT / "_" DIGIT ).
template <class IsDigit>
bool digitsWithUnderscores(std::string_view& s, IsDigit isDigit) {
  if (s.empty() || !isDigit(s.front())) return false;
  s.remove_prefix(1);
  while (!s.empty()) {
    if (isDigit(s.front())) {
      s.remove_prefix(1);
    } else if (s.front() == '_' && s.size() > 1 && isDigit(s[1])) {
      s.remove_prefix(2);
    } else {
      break;
    }
  }
  return true;
}

// dec-int = [ "-" / "+" ] unsigned-dec-int; unsigned-dec-int = DIGIT / digit1-9 1*(...).
bool decInt(std::string_view& s) {
  if (!s.empty() && (s.front() == '+' || s.front() == '-')) s.remove_prefix(1);
  if (take(s, '0')) return true;  // a leading zero stands alone
  return digitsWithUnderscores(s, digit);
}

// exactly n digits
bool fixedDigits(std::string_view& s, int n) {
  for (int k = 0; k < n; ++k)
    if (s.empty() || !digit(s.front()))
      return false;
    else
      s.remove_prefix(1);
  return true;
}

// full-date = 4DIGIT "-" 2DIGIT "-" 2DIGIT
bool fullDate(std::string_view& s) {
  return fixedDigits(s, 4) && take(s, '-') && fixedDigits(s, 2) && take(s, '-') &&
         fixedDigits(s, 2);
}

// partial-time = 2DIGIT ":" 2DIGIT ":" 2DIGIT [ "." 1*DIGIT ]
bool partialTime(std::string_view& s) {
  if (!(fixedDigits(s, 2) && take(s, ':') && fixedDigits(s, 2) && take(s, ':') &&
        fixedDigits(s, 2)))
    return false;
  if (!take(s, '.')) return true;
  if (s.empty() || !digit(s.front())) return false;
  while (!s.empty() && digit(s.front())) s.remove_prefix(1);
  return true;
}

// time-offset = "Z" / "z" / ( "+" / "-" ) 2DIGIT ":" 2DIGIT, optional here (local date-time)
bool optionalOffset(std::string_view& s) {
  if (take(s, 'Z') || take(s, 'z')) return true;
  if (s.empty() || (s.front() != '+' && s.front() != '-')) return true;
  s.remove_prefix(1);
  return fixedDigits(s, 2) && take(s, ':') && fixedDigits(s, 2);
}

bool dateOrDateTime(std::string_view s) {
  if (!fullDate(s)) return false;
  if (s.empty()) return true;  // local-date
  if (!(take(s, 'T') || take(s, 't') || take(s, ' '))) return false;
  return partialTime(s) && optionalOffset(s) && s.empty();
}

bool number(std::string_view s) {
  for (std::string_view special : {"inf", "nan", "+inf", "+nan", "-inf", "-nan"})
    if (s == special) return true;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'o' || s[1] == 'b')) {
    const char base = s[1];
    s.remove_prefix(2);
    const bool ok = base == 'x'   ? digitsWithUnderscores(s, hexDigit)
                    : base == 'o' ? digitsWithUnderscores(s, octDigit)
                                  : digitsWithUnderscores(s, binDigit);
    return ok && s.empty();
  }
  if (!decInt(s)) return false;
  if (take(s, '.') && !digitsWithUnderscores(s, digit)) return false;  // frac
  if (take(s, 'e') || take(s, 'E')) {                                  // exp
    if (!s.empty() && (s.front() == '+' || s.front() == '-')) s.remove_prefix(1);
    if (!digitsWithUnderscores(s, digit)) return false;
  }
  return s.empty();
}

}  // namespace

bool isTomlScalar(std::string_view token) {
  if (token == "true" || token == "false") return true;
  if (token.size() >= 10 && digit(token[0]) && token[4] == '-') return dateOrDateTime(token);
  if (token.size() >= 8 && digit(token[0]) && token[2] == ':') {  // local-time
    std::string_view s = token;
    return partialTime(s) && s.empty();
  }
  return number(token);
}

}  // namespace partsim
