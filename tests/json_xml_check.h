// json_xml_check.h — for the tests of machine-readable output: a small strict JSON parser
// (RFC 8259: objects, arrays, strings with escapes, numbers, true/false/null; throws on any
// syntax error) into a tree with path look-ups, and an XML 1.0 well-formedness check (tags
// balanced, attribute values quoted, no raw '<' or stray '&' in text or attributes).
#pragma once

#include <cctype>
#include <cstdlib>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace testutil {

struct Json {
  enum Kind { Null, Bool, Number, String, Array, Object } kind = Null;
  bool b = false;
  double num = 0.0;
  std::string str;
  std::vector<Json> items;
  std::map<std::string, Json> fields;
  std::vector<std::string> order;  // keys in document order

  const Json& operator[](const std::string& key) const {
    const auto it = fields.find(key);
    if (kind != Object || it == fields.end()) throw std::runtime_error("no key " + key);
    return it->second;
  }
  const Json& operator[](std::size_t i) const { return items.at(i); }
  bool has(const std::string& key) const { return fields.count(key) > 0; }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : s_(text) {}
  Json parseDocument() {
    Json v = value();
    ws();
    if (i_ != s_.size()) fail("trailing text");
    return v;
  }

 private:
  const std::string& s_;
  std::size_t i_ = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("JSON: " + what + " at byte " + std::to_string(i_));
  }
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\t' || s_[i_] == '\r'))
      ++i_;
  }
  void expect(char c) {
    ws();
    if (i_ >= s_.size() || s_[i_] != c) fail(std::string("expected '") + c + "'");
    ++i_;
  }
  bool literal(const char* word) {
    const std::string w(word);
    if (s_.compare(i_, w.size(), w) != 0) return false;
    i_ += w.size();
    return true;
  }
  std::string string() {
    expect('"');
    std::string out;
    while (true) {
      if (i_ >= s_.size()) fail("unterminated string");
      const auto c = static_cast<unsigned char>(s_[i_++]);
      if (c == '"') return out;
      if (c < 0x20) fail("raw control character in string");
      if (c != '\\') {
        out += static_cast<char>(c);
        continue;
      }
      if (i_ >= s_.size()) fail("bad escape");
      const char e = s_[i_++];
      if (e == 'u') {
        if (i_ + 4 > s_.size()) fail("bad \\u");
        for (int k = 0; k < 4; ++k)
          if (!std::isxdigit(static_cast<unsigned char>(s_[i_ + static_cast<std::size_t>(k)])))
            fail("bad \\u");
        const long cp = std::strtol(s_.substr(i_, 4).c_str(), nullptr, 16);
        i_ += 4;
        out += cp < 0x80 ? std::string(1, static_cast<char>(cp)) : std::string("?");
      } else {
        const std::string from = "\"\\/bfnrt", to = "\"\\/\b\f\n\r\t";
        const auto k = from.find(e);
        if (k == std::string::npos) fail("bad escape");
        out += to[k];
      }
    }
  }
  Json value() {
    ws();
    if (i_ >= s_.size()) fail("unexpected end");
    Json v;
    const char c = s_[i_];
    if (c == '{') {
      v.kind = Json::Object;
      ++i_;
      ws();
      if (i_ < s_.size() && s_[i_] == '}') return ++i_, v;
      while (true) {
        const std::string key = string();
        expect(':');
        if (v.fields.count(key)) fail("duplicate key " + key);
        v.order.push_back(key);
        v.fields[key] = value();
        ws();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        expect('}');
        return v;
      }
    }
    if (c == '[') {
      v.kind = Json::Array;
      ++i_;
      ws();
      if (i_ < s_.size() && s_[i_] == ']') return ++i_, v;
      while (true) {
        v.items.push_back(value());
        ws();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        expect(']');
        return v;
      }
    }
    if (c == '"') {
      v.kind = Json::String;
      v.str = string();
      return v;
    }
    if (literal("true")) return v.kind = Json::Bool, v.b = true, v;
    if (literal("false")) return v.kind = Json::Bool, v;
    if (literal("null")) return v;
    // number: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
    const std::size_t start = i_;
    if (s_[i_] == '-') ++i_;
    auto digits = [&] {
      const std::size_t d = i_;
      while (i_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_]))) ++i_;
      if (i_ == d) fail("bad number");
    };
    if (i_ < s_.size() && s_[i_] == '0')
      ++i_;
    else
      digits();
    if (i_ < s_.size() && s_[i_] == '.') ++i_, digits();
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      ++i_;
      if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
      digits();
    }
    v.kind = Json::Number;
    v.num = std::strtod(s_.substr(start, i_ - start).c_str(), nullptr);
    return v;
  }
};

inline Json parseJson(const std::string& text) { return JsonParser(text).parseDocument(); }

// "" when `xml` is well-formed (for the subset our writers emit: a declaration, elements with
// quoted attributes, text, the five predefined entities and &#N;), else what is wrong.
inline std::string xmlProblem(const std::string& xml) {
  std::vector<std::string> open;
  std::size_t i = 0;
  auto entityOk = [&](std::size_t at) {
    const std::size_t semi = xml.find(';', at);
    if (semi == std::string::npos) return false;
    const std::string e = xml.substr(at + 1, semi - at - 1);
    if (e == "amp" || e == "lt" || e == "gt" || e == "quot" || e == "apos") return true;
    if (e.size() > 1 && e[0] == '#') {
      for (std::size_t k = 1; k < e.size(); ++k)
        if (!std::isdigit(static_cast<unsigned char>(e[k]))) return false;
      return true;
    }
    return false;
  };
  if (xml.rfind("<?xml ", 0) == 0) i = xml.find("?>") + 2;
  bool root = false;
  while (i < xml.size()) {
    if (xml[i] == '&') {
      if (!entityOk(i)) return "bad entity at " + std::to_string(i);
      ++i;
      continue;
    }
    if (static_cast<unsigned char>(xml[i]) < 0x20 && xml[i] != '\n' && xml[i] != '\t' &&
        xml[i] != '\r')
      return "control character at " + std::to_string(i);
    if (xml[i] == '>') return "raw '>' outside a tag is fine in XML, but not emitted by us";
    if (xml[i] != '<') {
      if (open.empty() && !std::isspace(static_cast<unsigned char>(xml[i])))
        return "text outside the root";
      ++i;
      continue;
    }
    const bool closing = i + 1 < xml.size() && xml[i + 1] == '/';
    std::size_t j = i + (closing ? 2 : 1);
    std::string name;
    while (j < xml.size() && (std::isalnum(static_cast<unsigned char>(xml[j])) || xml[j] == '_'))
      name += xml[j++];
    if (name.empty()) return "tag without a name at " + std::to_string(i);
    if (closing) {
      if (open.empty() || open.back() != name) return "unbalanced </" + name + ">";
      open.pop_back();
      if (j >= xml.size() || xml[j] != '>') return "bad closing tag";
      i = j + 1;
      continue;
    }
    if (open.empty() && root) return "second root element";
    root = true;
    // attributes: name="value" (no '<', '&' only as an entity)
    while (true) {
      while (j < xml.size() && std::isspace(static_cast<unsigned char>(xml[j]))) ++j;
      if (j >= xml.size()) return "unterminated tag";
      if (xml[j] == '>') {
        open.push_back(name);
        ++j;
        break;
      }
      if (xml.compare(j, 2, "/>") == 0) {
        j += 2;
        break;
      }
      std::string attr;
      while (j < xml.size() && (std::isalnum(static_cast<unsigned char>(xml[j])) || xml[j] == '_'))
        attr += xml[j++];
      if (attr.empty() || j + 1 >= xml.size() || xml[j] != '=' || xml[j + 1] != '"')
        return "bad attribute in <" + name + ">";
      j += 2;
      while (j < xml.size() && xml[j] != '"') {
        if (xml[j] == '<') return "raw '<' in an attribute of <" + name + ">";
        if (xml[j] == '&' && !entityOk(j)) return "bad entity in an attribute of <" + name + ">";
        if (static_cast<unsigned char>(xml[j]) < 0x20) return "control character in attribute";
        ++j;
      }
      if (j >= xml.size()) return "unterminated attribute";
      ++j;
    }
    i = j;
  }
  if (!open.empty()) return "unclosed <" + open.back() + ">";
  if (!root) return "no root element";
  return "";
}

}  // namespace testutil
