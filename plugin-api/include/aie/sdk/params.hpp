// Parameter declarations, validation and typed access — shared by plugins
// (through the SDK) and the host (to refuse a bad mission before any frame).
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "params.pb.h"

namespace aie::sdk {

// Thrown by validation; the SDK maps it to AIE_ERR_OUT_OF_RANGE or
// AIE_ERR_INVALID_ARGUMENT at the C boundary.
struct ParamError : std::invalid_argument {
  enum class Kind { Unknown, Type, Range } kind;
  std::string param;  // the offending parameter, when there is one
  ParamError(Kind k, const std::string& what, std::string name = "")
      : std::invalid_argument(what), kind(k), param(std::move(name)) {}
};

inline const char* type_name(aie::v1::ParamType t) {
  switch (t) {
    case aie::v1::PARAM_NUMBER: return "number";
    case aie::v1::PARAM_INTEGER: return "integer";
    case aie::v1::PARAM_FLAG: return "flag";
    case aie::v1::PARAM_TEXT: return "text";
    default: return "unspecified";
  }
}

// Builders for a plugin's parameter table.
inline aie::v1::ParamSpec number_param(const std::string& name, double def, double lo, double hi,
                                       const std::string& description, const std::string& unit = "") {
  aie::v1::ParamSpec s;
  s.set_name(name);
  s.set_type(aie::v1::PARAM_NUMBER);
  s.mutable_default_value()->set_number(def);
  s.set_min(lo);
  s.set_max(hi);
  s.set_description(description);
  s.set_unit(unit);
  return s;
}

inline aie::v1::ParamSpec integer_param(const std::string& name, int64_t def, int64_t lo, int64_t hi,
                                        const std::string& description, const std::string& unit = "") {
  aie::v1::ParamSpec s;
  s.set_name(name);
  s.set_type(aie::v1::PARAM_INTEGER);
  s.mutable_default_value()->set_integer(def);
  s.set_min(static_cast<double>(lo));
  s.set_max(static_cast<double>(hi));
  s.set_description(description);
  s.set_unit(unit);
  return s;
}

inline aie::v1::ParamSpec flag_param(const std::string& name, bool def, const std::string& description) {
  aie::v1::ParamSpec s;
  s.set_name(name);
  s.set_type(aie::v1::PARAM_FLAG);
  s.mutable_default_value()->set_flag(def);
  s.set_description(description);
  return s;
}

inline aie::v1::ParamSpec text_param(const std::string& name, const std::string& def,
                                     const std::vector<std::string>& choices,
                                     const std::string& description) {
  aie::v1::ParamSpec s;
  s.set_name(name);
  s.set_type(aie::v1::PARAM_TEXT);
  s.mutable_default_value()->set_text(def);
  for (const auto& c : choices) s.add_choices(c);
  s.set_description(description);
  return s;
}

// Mission and plan messages keep parameters as a flat repeated Param.
template <class Repeated>
aie::v1::ParamSet to_param_set(const Repeated& params) {
  aie::v1::ParamSet out;
  for (const auto& p : params) *out.add_params() = p;
  return out;
}

inline std::string value_to_string(const aie::v1::Param& p) {
  std::ostringstream o;
  switch (p.value_case()) {
    case aie::v1::Param::kNumber: o << p.number(); break;
    case aie::v1::Param::kInteger: o << p.integer(); break;
    case aie::v1::Param::kFlag: o << (p.flag() ? "true" : "false"); break;
    case aie::v1::Param::kText: o << '"' << p.text() << '"'; break;
    default: o << "(no value)"; break;
  }
  return o.str();
}

inline std::string value_to_string(const aie::v1::ParamValue& v) {
  aie::v1::Param p;
  switch (v.value_case()) {
    case aie::v1::ParamValue::kNumber: p.set_number(v.number()); break;
    case aie::v1::ParamValue::kInteger: p.set_integer(v.integer()); break;
    case aie::v1::ParamValue::kFlag: p.set_flag(v.flag()); break;
    case aie::v1::ParamValue::kText: p.set_text(v.text()); break;
    default: break;
  }
  return value_to_string(p);
}

// Validated, typed parameters: defaults from the specs, overridden by a
// ParamSet. Construction throws ParamError naming the parameter.
class Params {
 public:
  Params() = default;

  Params(const std::vector<aie::v1::ParamSpec>& specs, const aie::v1::ParamSet& given,
         const std::string& owner = "") {
    for (const auto& s : specs) {
      specs_[s.name()] = s;
      aie::v1::Param p;
      p.set_name(s.name());
      const auto& d = s.default_value();
      switch (d.value_case()) {
        case aie::v1::ParamValue::kNumber: p.set_number(d.number()); break;
        case aie::v1::ParamValue::kInteger: p.set_integer(d.integer()); break;
        case aie::v1::ParamValue::kFlag: p.set_flag(d.flag()); break;
        case aie::v1::ParamValue::kText: p.set_text(d.text()); break;
        default: break;
      }
      values_[s.name()] = p;
    }
    apply(given, owner);
  }

  // Overlay more values (per-frame overrides); same validation.
  void apply(const aie::v1::ParamSet& given, const std::string& owner = "") {
    const std::string who = owner.empty() ? "" : owner + ": ";
    for (const auto& p : given.params()) {
      auto it = specs_.find(p.name());
      if (it == specs_.end()) {
        std::string known;
        for (const auto& kv : specs_) known += (known.empty() ? "" : ", ") + kv.first;
        throw ParamError(ParamError::Kind::Unknown,
                         who + "unknown parameter '" + p.name() + "' (known: " +
                             (known.empty() ? "none" : known) + ")",
                         p.name());
      }
      try {
        values_[p.name()] = check(it->second, p, who);
      } catch (ParamError& e) {
        e.param = p.name();
        throw;
      }
    }
  }

  double number(const std::string& name) const {
    const auto& p = get(name);
    if (p.value_case() == aie::v1::Param::kInteger) return static_cast<double>(p.integer());
    return p.number();
  }
  int64_t integer(const std::string& name) const { return get(name).integer(); }
  bool flag(const std::string& name) const { return get(name).flag(); }
  const std::string& text(const std::string& name) const { return get(name).text(); }

  // The effective values, in name order (for logs and JSON).
  aie::v1::ParamSet to_param_set() const {
    aie::v1::ParamSet out;
    for (const auto& kv : values_) *out.add_params() = kv.second;
    return out;
  }

 private:
  const aie::v1::Param& get(const std::string& name) const {
    auto it = values_.find(name);
    if (it == values_.end()) throw std::logic_error("parameter '" + name + "' is not declared");
    return it->second;
  }

  static aie::v1::Param check(const aie::v1::ParamSpec& s, const aie::v1::Param& given,
                              const std::string& who) {
    aie::v1::Param p = given;
    const auto bad_type = [&]() {
      return ParamError(ParamError::Kind::Type, who + "parameter '" + s.name() + "' wants a " +
                                                    type_name(s.type()) + ", got " +
                                                    value_to_string(given));
    };
    switch (s.type()) {
      case aie::v1::PARAM_NUMBER:
        if (p.value_case() == aie::v1::Param::kInteger) p.set_number(static_cast<double>(given.integer()));
        if (p.value_case() != aie::v1::Param::kNumber) throw bad_type();
        if (!std::isfinite(p.number())) throw ParamError(ParamError::Kind::Range, who + "parameter '" + s.name() + "' is not finite");
        break;
      case aie::v1::PARAM_INTEGER:
        if (p.value_case() == aie::v1::Param::kNumber && std::floor(p.number()) == p.number() &&
            std::fabs(p.number()) < 9.0e15)
          p.set_integer(static_cast<int64_t>(given.number()));
        if (p.value_case() != aie::v1::Param::kInteger) throw bad_type();
        break;
      case aie::v1::PARAM_FLAG:
        if (p.value_case() != aie::v1::Param::kFlag) throw bad_type();
        break;
      case aie::v1::PARAM_TEXT:
        if (p.value_case() != aie::v1::Param::kText) throw bad_type();
        if (s.choices_size() > 0) {
          bool ok = false;
          std::string list;
          for (const auto& c : s.choices()) {
            ok = ok || c == p.text();
            list += (list.empty() ? "" : ", ") + c;
          }
          if (!ok)
            throw ParamError(ParamError::Kind::Range, who + "parameter '" + s.name() + "' = \"" + p.text() +
                                                          "\" is not one of: " + list);
        }
        break;
      default:
        throw bad_type();
    }
    if (s.type() == aie::v1::PARAM_NUMBER || s.type() == aie::v1::PARAM_INTEGER) {
      const double v = s.type() == aie::v1::PARAM_NUMBER ? p.number() : static_cast<double>(p.integer());
      if ((s.has_min() && v < s.min()) || (s.has_max() && v > s.max())) {
        std::ostringstream o;
        o << who << "parameter '" << s.name() << "' = " << v << " is outside its range [";
        if (s.has_min()) o << s.min(); else o << "-inf";
        o << ", ";
        if (s.has_max()) o << s.max(); else o << "inf";
        o << "]";
        throw ParamError(ParamError::Kind::Range, o.str());
      }
    }
    return p;
  }

  std::map<std::string, aie::v1::ParamSpec> specs_;
  std::map<std::string, aie::v1::Param> values_;
};

}  // namespace aie::sdk
