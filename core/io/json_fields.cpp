#include "core/io/json_fields.h"

#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace facecap::io {

const char* JsonTypeName(const nlohmann::json& value) {
  if (value.is_null()) return "null";
  if (value.is_boolean()) return "a boolean";
  if (value.is_number()) return "a number";
  if (value.is_string()) return "a string";
  if (value.is_array()) return "an array";
  return "an object";
}

JsonFields::JsonFields(const nlohmann::json& object, std::string source, std::string document, std::string path)
    : object_(object), source_(std::move(source)), document_(std::move(document)), path_(std::move(path)) {
  if (!object_.is_object()) Fail("", "an object", &object_);
}

std::string JsonFields::FieldName(std::string_view key) const {
  std::string name = path_;
  if (!key.empty()) name += (name.empty() || key.front() == '[' ? "" : ".") + std::string(key);
  return name.empty() ? "(root)" : name;
}

void JsonFields::Fail(std::string_view key, std::string_view expected, const nlohmann::json* found) const {
  std::string what = fmt::format("{} field \"{}\": {}", document_, FieldName(key), expected);
  what += found ? fmt::format(", found {}", JsonTypeName(*found)) : std::string(", but it is missing");
  throw FormatError(source_, {}, what);
}

const nlohmann::json* JsonFields::Find(std::string_view key) const {
  const auto it = object_.find(key);
  return it == object_.end() ? nullptr : &*it;
}

const nlohmann::json* JsonFields::Given(std::string_view key) const {
  const nlohmann::json* value = Find(key);
  return value && !value->is_null() ? value : nullptr;
}

std::string JsonFields::String(std::string_view key, std::string fallback) const {
  const nlohmann::json* v = Given(key);
  if (!v) return fallback;
  if (!v->is_string()) Fail(key, "a string", v);
  return v->get<std::string>();
}

std::optional<std::string> JsonFields::OptionalString(std::string_view key) const {
  if (!Given(key)) return std::nullopt;
  return String(key);
}

double JsonFields::Number(std::string_view key, double fallback) const {
  const nlohmann::json* v = Given(key);
  if (!v) return fallback;
  if (!v->is_number()) Fail(key, "a number", v);
  return v->get<double>();
}

std::optional<double> JsonFields::OptionalNumber(std::string_view key) const {
  if (!Given(key)) return std::nullopt;
  return Number(key, 0.0);
}

std::int64_t JsonFields::Integer(std::string_view key, std::int64_t fallback) const {
  const nlohmann::json* v = Given(key);
  if (!v) return fallback;
  if (v->is_number_integer()) return v->get<std::int64_t>();
  if (v->is_number_float()) {
    const double d = v->get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 9.0e15) return static_cast<std::int64_t>(d);
  }
  Fail(key, "an integer", v);
}

std::optional<std::int64_t> JsonFields::OptionalInteger(std::string_view key) const {
  if (!Given(key)) return std::nullopt;
  return Integer(key, 0);
}

bool JsonFields::Bool(std::string_view key, bool fallback) const {
  const nlohmann::json* v = Given(key);
  if (!v) return fallback;
  if (!v->is_boolean()) Fail(key, "true or false", v);
  return v->get<bool>();
}

const nlohmann::json* JsonFields::Array(std::string_view key) const {
  const nlohmann::json* v = Given(key);
  if (v && !v->is_array()) Fail(key, "an array", v);
  return v;
}

std::string JsonFields::RequiredString(std::string_view key, std::string_view what) const {
  if (!Given(key)) Fail(key, what);
  return String(key);
}

double JsonFields::RequiredNumber(std::string_view key, std::string_view what) const {
  if (!Given(key)) Fail(key, what);
  return Number(key, 0.0);
}

std::int64_t JsonFields::RequiredInteger(std::string_view key, std::string_view what) const {
  if (!Given(key)) Fail(key, what);
  return Integer(key, 0);
}

bool JsonFields::RequiredBool(std::string_view key, std::string_view what) const {
  if (!Given(key)) Fail(key, what);
  return Bool(key, false);
}

const nlohmann::json& JsonFields::RequiredArray(std::string_view key, std::string_view what) const {
  const nlohmann::json* v = Array(key);
  if (!v) Fail(key, what);
  return *v;
}

JsonFields JsonFields::Element(std::string_view key, std::size_t index, const nlohmann::json& array) const {
  const std::string element = fmt::format("{}[{}]", key, index);
  const nlohmann::json& item = array.at(index);
  if (!item.is_object()) Fail(element, "an object", &item);
  return JsonFields(item, source_, document_, FieldName(element));
}

}  // namespace facecap::io
