// A small streaming JSON writer for the CLI's machine-readable outputs
// (one record per line or one document), without a new dependency.
#pragma once

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace aie::host {

inline std::string json_escape(const std::string& s) {
  std::string o;
  o.reserve(s.size() + 2);
  o += '"';
  for (unsigned char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\r': o += "\\r"; break;
      case '\t': o += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          o += buf;
        } else {
          o += static_cast<char>(c);
        }
    }
  }
  o += '"';
  return o;
}

inline std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";  // JSON has no NaN/inf
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// Builds one JSON object; values are added in order.
class JsonObject {
 public:
  JsonObject& add(const std::string& k, const std::string& v) { return raw(k, json_escape(v)); }
  JsonObject& add(const std::string& k, const char* v) { return raw(k, json_escape(v)); }
  JsonObject& add(const std::string& k, double v) { return raw(k, json_number(v)); }
  JsonObject& add(const std::string& k, int v) { return raw(k, std::to_string(v)); }
  JsonObject& add(const std::string& k, long v) { return raw(k, std::to_string(v)); }
  JsonObject& add(const std::string& k, long long v) { return raw(k, std::to_string(v)); }
  JsonObject& add(const std::string& k, unsigned long v) { return raw(k, std::to_string(v)); }
  JsonObject& add(const std::string& k, unsigned long long v) { return raw(k, std::to_string(v)); }
  JsonObject& add(const std::string& k, unsigned v) { return raw(k, std::to_string(v)); }
  JsonObject& add(const std::string& k, bool v) { return raw(k, v ? "true" : "false"); }
  JsonObject& add(const std::string& k, const JsonObject& v) { return raw(k, v.str()); }
  JsonObject& add(const std::string& k, const std::vector<std::string>& raw_values) {
    std::string s = "[";
    for (size_t i = 0; i < raw_values.size(); ++i) s += (i ? "," : "") + raw_values[i];
    return raw(k, s + "]");
  }
  // value must already be valid JSON
  JsonObject& raw(const std::string& k, const std::string& value) {
    body_ += (body_.empty() ? "" : ",") + json_escape(k) + ":" + value;
    return *this;
  }
  std::string str() const { return "{" + body_ + "}"; }

 private:
  std::string body_;
};

}  // namespace aie::host
