#pragma once
// Reading the fields of a JSON object from a file with errors a user can act on: every missing or
// wrongly typed field is a FormatError naming the file and the field, e.g.
//   /s/takes/t-1/take.json: take.json field "gaps[2].frames": an integer, found a string
// (take records, the aligner export's manifest, …).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace facecap::io {

// "null", "a boolean", "a number", "a string", "an array", "an object".
const char* JsonTypeName(const nlohmann::json& value);

class JsonFields {
 public:
  // `document` names the kind of file in messages ("take.json", "aligner manifest"); `path` is
  // where this object sits in it ("takes[3]"; empty for the root). Throws FormatError unless
  // `object` is a JSON object.
  JsonFields(const nlohmann::json& object, std::string source, std::string document, std::string path = {});

  // Throws "<document> field "<path.key>": <expected>, found <type of found>" (", but it is
  // missing" without `found`); an empty key names the object itself.
  [[noreturn]] void Fail(std::string_view key, std::string_view expected, const nlohmann::json* found = nullptr) const;

  const nlohmann::json* Find(std::string_view key) const;   // present (null included)
  const nlohmann::json* Given(std::string_view key) const;  // present and not null

  // Absent or null: the fallback (or nullopt). Present with another type: Fail. Integer() also
  // takes a number with no fraction (120.0, as some tools write integers).
  std::string String(std::string_view key, std::string fallback = {}) const;
  std::optional<std::string> OptionalString(std::string_view key) const;
  double Number(std::string_view key, double fallback) const;
  std::optional<double> OptionalNumber(std::string_view key) const;
  std::int64_t Integer(std::string_view key, std::int64_t fallback) const;
  std::optional<std::int64_t> OptionalInteger(std::string_view key) const;
  bool Bool(std::string_view key, bool fallback) const;
  const nlohmann::json* Array(std::string_view key) const;  // nullptr when absent or null

  // Absent or null: Fail saying what the field holds (`what`, e.g. "the marker rate in Hz").
  std::string RequiredString(std::string_view key, std::string_view what = "a string") const;
  double RequiredNumber(std::string_view key, std::string_view what = "a number") const;
  std::int64_t RequiredInteger(std::string_view key, std::string_view what = "an integer") const;
  bool RequiredBool(std::string_view key, std::string_view what = "true or false") const;
  const nlohmann::json& RequiredArray(std::string_view key, std::string_view what = "an array") const;

  // Each element of the array `key` (when given) must be an object; `read` gets its fields.
  template <typename Read>
  void ForEachObject(std::string_view key, Read&& read) const {
    const nlohmann::json* array = Array(key);
    if (!array) return;
    for (std::size_t i = 0; i < array->size(); ++i) read(Element(key, i, *array));
  }
  // The fields of element `index` of the array `key` (Fail unless it is an object).
  JsonFields Element(std::string_view key, std::size_t index, const nlohmann::json& array) const;

  const nlohmann::json& object() const { return object_; }

 private:
  std::string FieldName(std::string_view key) const;

  const nlohmann::json& object_;
  std::string source_, document_, path_;
};

}  // namespace facecap::io
