#include "prefmarl/core/params.hpp"

#include <algorithm>
#include <charconv>
#include <limits>
#include <cmath>
#include <sstream>

#include "prefmarl/core/config.hpp"
#include "prefmarl/core/error.hpp"

namespace prefmarl {
namespace {

std::string Describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "null";
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}

bool ParseBool(const YAML::Node& node, bool* out) {
  if (!node.IsScalar()) return false;
  const std::string& text = node.Scalar();
  if (text == "true" || text == "True" || text == "yes" || text == "on") { *out = true; return true; }
  if (text == "false" || text == "False" || text == "no" || text == "off") { *out = false; return true; }
  return false;
}

bool ParseInt(const YAML::Node& node, int64_t* out) {
  if (!node.IsScalar()) return false;
  const std::string& text = node.Scalar();
  std::size_t used = 0;
  try {
    const long long value = std::stoll(text, &used, 10);
    if (used != text.size()) return false;
    *out = value;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

bool ParseDouble(const YAML::Node& node, double* out) {
  if (!node.IsScalar()) return false;
  const std::string& text = node.Scalar();
  std::size_t used = 0;
  try {
    const double value = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(value)) return false;
    *out = value;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

std::string FormatNumber(double value);

// The shortest text that reads back as the same double ("0.98", not "0.97999999999999998"), so
// that saved configs read as they were written.
YAML::Node DoubleNode(double value) {
  char text[64];
  const auto result = std::to_chars(text, text + sizeof(text), value);
  return YAML::Node(std::string(text, result.ptr));
}

// Converts `given` to the canonical node for `spec` or throws naming the key and what was found.
YAML::Node Canonical(const ParamSpec& spec, const YAML::Node& given, const std::string& context) {
  auto wrong_type = [&]() -> ConfigError {
    return ConfigError(context + ": parameter '" + spec.name + "' expects " + ToString(spec.type) +
                       ", got " + Describe(given) + OriginNote(given));
  };
  auto check_number = [&](double value) {
    const bool below = spec.min && (spec.min_exclusive ? value <= *spec.min : value < *spec.min);
    const bool above = spec.max && value > *spec.max;
    if (below || above) {
      const std::string constraint = spec.ConstraintText();
      throw ConfigError(context + ": parameter '" + spec.name + "' must be " +
                        (above && constraint.find(FormatNumber(*spec.max)) == std::string::npos
                             ? "<= " + FormatNumber(*spec.max)
                             : constraint) +
                        ", got " + Describe(given) + OriginNote(given));
    }
  };
  YAML::Node out;
  switch (spec.type) {
    case ParamType::kBool: {
      bool b;
      if (!ParseBool(given, &b)) throw wrong_type();
      out = b;
      break;
    }
    case ParamType::kInt: {
      int64_t i;
      if (!ParseInt(given, &i)) throw wrong_type();
      check_number(static_cast<double>(i));
      out = i;
      break;
    }
    case ParamType::kDouble: {
      double d;
      if (!ParseDouble(given, &d)) throw wrong_type();
      check_number(d);
      out = DoubleNode(d);
      break;
    }
    case ParamType::kString: {
      if (!given.IsScalar()) throw wrong_type();
      const std::string text = given.Scalar();
      if (!spec.choices.empty()) {
        bool ok = false;
        for (const auto& c : spec.choices) ok = ok || c == text;
        if (!ok) {
          throw ConfigError(context + ": parameter '" + spec.name + "' must be " +
                            spec.ConstraintText() + ", got '" + text + "'" + OriginNote(given));
        }
      }
      out = text;
      break;
    }
    case ParamType::kDoubleList:
    case ParamType::kIntList: {
      if (!given.IsSequence() || given.size() == 0) throw wrong_type();
      if (spec.list_size != 0 && given.size() != spec.list_size) {
        throw ConfigError(context + ": parameter '" + spec.name + "' must have " +
                          std::to_string(spec.list_size) + " elements, got " +
                          std::to_string(given.size()) + OriginNote(given));
      }
      out = YAML::Node(YAML::NodeType::Sequence);
      for (const auto& element : given) {
        if (spec.type == ParamType::kIntList) {
          int64_t i;
          if (!ParseInt(element, &i)) throw wrong_type();
          check_number(static_cast<double>(i));
          out.push_back(i);
        } else {
          double d;
          if (!ParseDouble(element, &d)) throw wrong_type();
          check_number(d);
          out.push_back(DoubleNode(d));
        }
      }
      out.SetStyle(YAML::EmitterStyle::Flow);
      break;
    }
    case ParamType::kStringList: {
      if (!given.IsSequence()) throw wrong_type();
      out = YAML::Node(YAML::NodeType::Sequence);
      for (const auto& element : given) {
        if (!element.IsScalar()) throw wrong_type();
        if (!spec.choices.empty() &&
            std::find(spec.choices.begin(), spec.choices.end(), element.Scalar()) == spec.choices.end()) {
          throw ConfigError(context + ": every element of parameter '" + spec.name + "' must be " +
                            spec.ConstraintText() + ", got '" + element.Scalar() + "'" + OriginNote(element));
        }
        out.push_back(element.Scalar());
      }
      out.SetStyle(YAML::EmitterStyle::Flow);
      break;
    }
  }
  return out;
}

std::string FormatNumber(double value) { return DoubleNode(value).Scalar(); }

}  // namespace

const char* ToString(ParamType type) {
  switch (type) {
    case ParamType::kBool: return "bool";
    case ParamType::kInt: return "int";
    case ParamType::kDouble: return "double";
    case ParamType::kString: return "string";
    case ParamType::kDoubleList: return "list<double>";
    case ParamType::kIntList: return "list<int>";
    case ParamType::kStringList: return "list<string>";
  }
  return "?";
}

namespace {
ParamSpec MakeSpec(std::string name, ParamType type, YAML::Node value, std::string doc) {
  ParamSpec spec;
  spec.name = std::move(name);
  spec.type = type;
  spec.default_value = std::move(value);
  spec.doc = std::move(doc);
  return spec;
}
}  // namespace

ParamSpec ParamSpec::Bool(std::string name, bool value, std::string doc) {
  return MakeSpec(std::move(name), ParamType::kBool, YAML::Node(value), std::move(doc));
}
ParamSpec ParamSpec::Int(std::string name, int64_t value, std::string doc) {
  ParamSpec spec = MakeSpec(std::move(name), ParamType::kInt, YAML::Node(value), std::move(doc));
  spec.max = static_cast<double>(std::numeric_limits<int32_t>::max());
  return spec;
}
ParamSpec ParamSpec::Double(std::string name, double value, std::string doc) {
  return MakeSpec(std::move(name), ParamType::kDouble, DoubleNode(value), std::move(doc));
}
ParamSpec ParamSpec::String(std::string name, std::string value, std::string doc) {
  return MakeSpec(std::move(name), ParamType::kString, YAML::Node(value), std::move(doc));
}
ParamSpec ParamSpec::DoubleList(std::string name, std::vector<double> value, std::string doc) {
  YAML::Node node(YAML::NodeType::Sequence);
  for (double v : value) node.push_back(DoubleNode(v));
  return MakeSpec(std::move(name), ParamType::kDoubleList, node, std::move(doc));
}
ParamSpec ParamSpec::IntList(std::string name, std::vector<int64_t> value, std::string doc) {
  YAML::Node node(YAML::NodeType::Sequence);
  for (int64_t v : value) node.push_back(v);
  ParamSpec spec = MakeSpec(std::move(name), ParamType::kIntList, node, std::move(doc));
  spec.max = static_cast<double>(std::numeric_limits<int32_t>::max());
  return spec;
}

ParamSpec ParamSpec::StringList(std::string name, std::vector<std::string> value, std::string doc) {
  YAML::Node node(YAML::NodeType::Sequence);
  for (const auto& v : value) node.push_back(v);
  return MakeSpec(std::move(name), ParamType::kStringList, node, std::move(doc));
}

ParamSpec& ParamSpec::Min(double bound) { min = bound; min_exclusive = false; return *this; }
ParamSpec& ParamSpec::Max(double bound) { max = bound; return *this; }
ParamSpec& ParamSpec::Range(double lo, double hi) { Min(lo); return Max(hi); }
ParamSpec& ParamSpec::Positive() { min = 0.0; min_exclusive = true; return *this; }
ParamSpec& ParamSpec::NonNegative() { return Min(0.0); }
ParamSpec& ParamSpec::Choices(std::vector<std::string> values) { choices = std::move(values); return *this; }
ParamSpec& ParamSpec::Size(std::size_t n) { list_size = n; return *this; }
ParamSpec& ParamSpec::InOlderFiles(YAML::Node value) {
  in_older_files = std::move(value);
  return *this;
}

std::string ParamSpec::ConstraintText() const {
  if (!choices.empty()) {
    std::string text = "one of ";
    for (std::size_t i = 0; i < choices.size(); ++i) text += (i ? ", " : "") + choices[i];
    return text;
  }
  // The implicit 32-bit bound of int parameters goes without saying.
  const bool int_type = type == ParamType::kInt || type == ParamType::kIntList;
  const std::optional<double> max = int_type && this->max == static_cast<double>(std::numeric_limits<int32_t>::max())
                                        ? std::nullopt
                                        : this->max;
  if (min && max) {
    return std::string("in ") + (min_exclusive ? "(" : "[") + FormatNumber(*min) + ", " +
           FormatNumber(*max) + "]";
  }
  if (min) return std::string(min_exclusive ? "> " : ">= ") + FormatNumber(*min);
  if (max) return "<= " + FormatNumber(*max);
  return "";
}

Params Params::Resolve(const ParamSpecs& specs, const YAML::Node& given, const std::string& context) {
  if (given.IsDefined() && !given.IsNull() && !given.IsMap()) {
    throw ConfigError(context + ": parameters must be a mapping of key: value, got " +
                      Describe(given) + OriginNote(given));
  }
  std::vector<std::string> known;
  for (const auto& spec : specs) known.push_back(spec.name);
  if (given.IsMap()) {
    for (const auto& item : given) {
      const std::string key = item.first.as<std::string>();
      if (std::find(known.begin(), known.end(), key) == known.end()) {
        std::string valid;
        for (const auto& spec : specs) valid += (valid.empty() ? "" : ", ") + spec.name;
        throw ConfigError(context + ": unknown parameter '" + key + "'" + UnknownKeyDetail(item.first, item.second, known) +
                          "; valid parameters: " + (valid.empty() ? "(none)" : valid));
      }
    }
  }
  Params params;
  params.context_ = context;
  for (const auto& spec : specs) {
    const bool given_here = given.IsMap() && given[spec.name].IsDefined();
    params.values_[spec.name] = Canonical(spec, given_here ? given[spec.name] : spec.default_value, context);
  }
  return params;
}

const YAML::Node Params::Lookup(const std::string& key) const {
  const YAML::Node node = values_[key];
  if (!node.IsDefined()) {
    throw ConfigError(context_ + ": no parameter '" + key + "' was declared");
  }
  return node;
}

bool Params::Has(const std::string& key) const { return values_[key].IsDefined(); }
bool Params::GetBool(const std::string& key) const { return Lookup(key).as<bool>(); }
int64_t Params::GetInt(const std::string& key) const { return Lookup(key).as<int64_t>(); }
double Params::GetDouble(const std::string& key) const { return Lookup(key).as<double>(); }
std::string Params::GetString(const std::string& key) const { return Lookup(key).as<std::string>(); }
std::vector<double> Params::GetDoubles(const std::string& key) const {
  return Lookup(key).as<std::vector<double>>();
}
std::vector<int64_t> Params::GetInts(const std::string& key) const {
  return Lookup(key).as<std::vector<int64_t>>();
}
std::vector<std::string> Params::GetStrings(const std::string& key) const {
  return Lookup(key).as<std::vector<std::string>>();
}

std::string Params::ToYamlString() const {
  YAML::Emitter out;
  out << values_;
  return out.c_str();
}

}  // namespace prefmarl
