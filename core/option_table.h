#pragma once
// Options described once (issue 19, as F3D describes its options once for command line, config
// file and UI). An OptionTable<Options> holds one row per option a user can set on an options
// struct: its dotted config name ("gap_fill.max_gap_s"), its command-line flag ("--max-gap"; none
// for options only a config file or a form sets), help, unit, kind, range or choices, and typed
// get/set on the struct. The default of a row is never written in the table: it is read from a
// default-constructed Options, so the struct stays the one place a default is written.
//
// From one table come the CLI flags (apps/facecap/option_flags.h), `--config FILE` (Apply),
// the JSON of the values used (ToJson: take history, prep and train reports) and the studio's forms
// (viewer/option_form.h). Values travel as JSON: a bool, an integer, a number, a string, or an
// array of strings; null for an optional field that is unset.
//
// Ranges in a row describe the rule for users (help, config errors, spin-box limits); the struct's
// Check() stays the authority and still runs after every value is set (rules between fields, such
// as pchip_max_gap_s <= max_gap_s, live only there).
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace facecap::core {

enum class OptionKind { kBool, kInt, kDouble, kString, kEnum, kList };
const char* ToString(OptionKind kind);  // "bool", "int", "double", "string", "enum", "list"

// One end of a numeric range.
struct OptionBound {
  double value = 0;
  bool inclusive = true;
};

// What a row is and accepts; everything but the typed access to the struct.
struct OptionSpec {
  std::string name;  // dotted config name, "gap_fill.max_gap_s"
  std::string flag;  // "--max-gap"; empty = config file and forms only
  std::string help;  // one sentence for CLI help, docs and tooltips
  std::string unit;  // "s", "mm", "Hz"; empty for counts and names
  OptionKind kind = OptionKind::kString;
  std::optional<OptionBound> lower, upper;  // kInt, kDouble
  std::vector<std::string> choices;         // kEnum: the names; kList: allowed items (empty = any)
  bool nullable = false;                    // an std::optional field: null (or "" as text) = unset
  std::string null_meaning;                 // what unset means, for help ("none": the variance is not used)
  bool wide = false;                        // kInt over a 64-bit field (a seed), else an int

  // "a number >= 0", "an integer in [1, 8]", "true or false", "one of auto, pchip", ...
  std::string Expected() const;
  // Empty when `value` is of the row's kind and in its range or choices, else what was expected.
  std::string Violation(const nlohmann::json& value) const;
  // A value as typed on a command line or in a form ("1.5", "true", "a,b", "" = unset when
  // nullable) → JSON. Throws OptionsError("<where>: expected …, got "<text>"") when it is not one.
  nlohmann::json ParseText(const std::string& text, const std::string& where) const;
  // The text ParseText reads back: "1.5", "true", "auto", "a,b"; "" for null.
  static std::string FormatValue(const nlohmann::json& value);
  // "unit; range" for help text, e.g. "s; >= 0" or "one of auto, pchip, pca"; empty when neither.
  std::string RuleText() const;
};

template <typename Options>
struct OptionRow : OptionSpec {
  std::function<nlohmann::json(const Options&)> get;
  // Sets a value already checked against the spec; may throw OptionsError for values the spec
  // cannot describe (an unknown stage name).
  std::function<void(Options&, const nlohmann::json&)> set;

  OptionRow& Unit(std::string text) { unit = std::move(text); return *this; }
  OptionRow& AtLeast(double v) { lower = OptionBound{v, true}; return *this; }
  OptionRow& Above(double v) { lower = OptionBound{v, false}; return *this; }
  OptionRow& AtMost(double v) { upper = OptionBound{v, true}; return *this; }
  OptionRow& Below(double v) { upper = OptionBound{v, false}; return *this; }
  OptionRow& Choices(std::vector<std::string> names) { choices = std::move(names); return *this; }
  OptionRow& Unset(std::string meaning) { null_meaning = std::move(meaning); return *this; }
};

namespace option_detail {
template <typename T> struct IsOptional : std::false_type {};
template <typename T> struct IsOptional<std::optional<T>> : std::true_type { using Value = T; };

template <typename T>
constexpr OptionKind KindOf() {
  if constexpr (std::is_same_v<T, bool>) return OptionKind::kBool;
  else if constexpr (std::is_integral_v<T>) return OptionKind::kInt;
  else if constexpr (std::is_floating_point_v<T>) return OptionKind::kDouble;
  else if constexpr (std::is_same_v<T, std::vector<std::string>>) return OptionKind::kList;
  else return OptionKind::kString;  // std::string, std::filesystem::path
}

template <typename T>
nlohmann::json ToJsonValue(const T& value) {
  if constexpr (std::is_same_v<T, std::filesystem::path>) return value.string();
  else return value;
}
template <typename T>
T FromJsonValue(const nlohmann::json& value) {
  if constexpr (std::is_same_v<T, std::filesystem::path>) return std::filesystem::path(value.get<std::string>());
  else return value.get<T>();
}

// A dotted name's parts: "gap_fill.max_gap_s" → {"gap_fill", "max_gap_s"}.
std::vector<std::string> SplitName(const std::string& name);
// Throws OptionsError "<source>: <why>".
[[noreturn]] void ThrowConfigError(const std::string& source, const std::string& why);
// Flattens a config object into (dotted key, value) pairs: nested objects are walked unless their
// dotted key is itself a name in `names`. Throws OptionsError naming `source` for a non-object.
std::vector<std::pair<std::string, nlohmann::json>> FlattenConfig(const nlohmann::json& config,
                                                                  const std::set<std::string>& names,
                                                                  const std::string& source);
// The known name nearest `key` (for "did you mean"), or empty.
std::string NearestName(const std::string& key, const std::set<std::string>& names);
// Reads and parses a JSON file (errors at the byte, naming the file).
nlohmann::json ReadConfigFile(const std::filesystem::path& path);
}  // namespace option_detail

template <typename Options>
class OptionTable {
 public:
  using Row = OptionRow<Options>;

  // `owner` is the prefix the struct's Check() uses for its own fields ("prep", "train"), so an
  // error from Check() can be traced to a row (RowNamedIn).
  explicit OptionTable(std::string owner = {}) : owner_(std::move(owner)) {}

  // A row over a plain field; the kind follows the field's type (bool, integer, floating point,
  // std::string or std::filesystem::path, std::vector<std::string>, std::optional of a number
  // or a string).
  template <typename T>
  Row& Add(std::string name, T Options::*field, std::string flag, std::string help) {
    Row row;
    row.name = std::move(name);
    row.flag = std::move(flag);
    row.help = std::move(help);
    if constexpr (option_detail::IsOptional<T>::value) {
      using V = typename option_detail::IsOptional<T>::Value;
      row.kind = option_detail::KindOf<V>();
      row.nullable = true;
      row.get = [field](const Options& o) -> nlohmann::json {
        return (o.*field) ? option_detail::ToJsonValue(*(o.*field)) : nlohmann::json(nullptr);
      };
      row.set = [field](Options& o, const nlohmann::json& v) {
        if (v.is_null()) (o.*field).reset();
        else o.*field = option_detail::FromJsonValue<V>(v);
      };
    } else {
      row.kind = option_detail::KindOf<T>();
      row.get = [field](const Options& o) { return option_detail::ToJsonValue(o.*field); };
      row.set = [field](Options& o, const nlohmann::json& v) { o.*field = option_detail::FromJsonValue<T>(v); };
      if constexpr (std::is_unsigned_v<T> && !std::is_same_v<T, bool>) row.AtLeast(0);
      if constexpr (std::is_integral_v<T> && sizeof(T) > sizeof(int)) row.wide = true;
    }
    rows_.push_back(std::move(row));
    return rows_.back();
  }

  // A row over an enum field, by its names (the first of several names of one value is the one
  // written back).
  template <typename E>
  Row& AddEnum(std::string name, E Options::*field, std::string flag, std::string help,
               std::vector<std::pair<std::string, E>> names) {
    Row row;
    row.name = std::move(name);
    row.flag = std::move(flag);
    row.help = std::move(help);
    row.kind = OptionKind::kEnum;
    for (const auto& [text, value] : names) row.choices.push_back(text);
    row.get = [field, names](const Options& o) -> nlohmann::json {
      for (const auto& [text, value] : names)
        if (o.*field == value) return text;
      return nullptr;  // a value without a name: Violation reports it
    };
    row.set = [field, names](Options& o, const nlohmann::json& v) {
      for (const auto& [text, value] : names)
        if (v.get<std::string>() == text) o.*field = value;
    };
    rows_.push_back(std::move(row));
    return rows_.back();
  }

  // A row with its own access (a field whose JSON form is not the field's: a set of stages).
  Row& AddCustom(Row row) {
    rows_.push_back(std::move(row));
    return rows_.back();
  }

  // Every row of `sub` under "<prefix>.", reaching `sub`'s struct through `field`. `prefix` is
  // also the owner the sub-struct's Check() names its fields with ("gap_fill.max_gap_s").
  template <typename Sub>
  void Nest(const std::string& prefix, Sub Options::*field, const OptionTable<Sub>& sub) {
    for (const auto& sub_row : sub.rows()) {
      Row row;
      static_cast<OptionSpec&>(row) = sub_row;
      row.name = prefix + "." + sub_row.name;
      row.get = [field, get = sub_row.get](const Options& o) { return get(o.*field); };
      row.set = [field, set = sub_row.set](Options& o, const nlohmann::json& v) { set(o.*field, v); };
      rows_.push_back(std::move(row));
    }
  }

  const std::vector<Row>& rows() const { return rows_; }
  const std::string& owner() const { return owner_; }
  const Row* Find(std::string_view name) const {
    for (const auto& row : rows_)
      if (row.name == name) return &row;
    return nullptr;
  }
  const Row* FindFlag(std::string_view flag) const {
    for (const auto& row : rows_)
      if (!row.flag.empty() && row.flag == flag) return &row;
    return nullptr;
  }
  std::set<std::string> Names() const {
    std::set<std::string> names;
    for (const auto& row : rows_) names.insert(row.name);
    return names;
  }

  // The values of `options` as nested JSON ({"gap_fill": {"max_gap_s": 1}}), every row.
  nlohmann::json ToJson(const Options& options) const {
    nlohmann::json json = nlohmann::json::object();
    for (const auto& row : rows_) {
      nlohmann::json* node = &json;
      for (const std::string& part : option_detail::SplitName(row.name)) node = &(*node)[part];
      *node = row.get(options);
    }
    return json;
  }
  // The defaults: a default-constructed struct's values.
  nlohmann::json Defaults() const { return ToJson(Options{}); }
  nlohmann::json DefaultOf(const Row& row) const { return row.get(Options{}); }

  // Sets one row from JSON, checked against its spec. `where` names the source in errors
  // ("cfg.json: key gap_fill.max_gap_s", "--max-gap").
  void Set(Options& options, const Row& row, const nlohmann::json& value, const std::string& where) const {
    const std::string violation = row.Violation(value);
    if (!violation.empty()) option_detail::ThrowConfigError(where, violation);
    try {
      row.set(options, value);
    } catch (const std::exception& error) {
      option_detail::ThrowConfigError(where, error.what());
    }
  }

  // Applies a config object (nested objects, dotted keys or both) to `options`. Unknown keys,
  // wrong types and values out of range throw OptionsError naming `source`, the key and what was
  // expected. Does not run Check().
  void Apply(const nlohmann::json& config, Options& options, const std::string& source) const {
    const std::set<std::string> names = Names();
    for (const auto& [key, value] : option_detail::FlattenConfig(config, names, source)) {
      const Row* row = Find(key);
      if (!row) {
        const std::string nearest = option_detail::NearestName(key, names);
        option_detail::ThrowConfigError(source, "unknown key \"" + key + "\"" +
                                                    (nearest.empty() ? "" : " (did you mean \"" + nearest + "\"?)") +
                                                    "; docs/options.md lists the keys");
      }
      Set(options, *row, value, source + ": key " + key);
    }
  }
  // Apply over a JSON file; errors name the file.
  void ApplyFile(const std::filesystem::path& path, Options& options) const {
    Apply(option_detail::ReadConfigFile(path), options, path.string());
  }

  // The row an error message of Check() is about ("gap_fill.max_gap_s = -1 must be >= 0"): the
  // row named earliest in the message, as "<owner>.<name>" or, for a dotted name (a nested
  // struct's field, named by its own owner), as "<name>", at a word start; the longest name where
  // two start at the same place. nullptr when none. A bare field name in the rule ("must be >=
  // pchip_max_gap_s") is not taken for its row.
  const Row* RowNamedIn(std::string_view message) const {
    const Row* best = nullptr;
    std::size_t best_at = std::string_view::npos, best_length = 0;
    auto first_at = [&](const std::string& text) {
      for (std::size_t at = message.find(text); at != std::string_view::npos; at = message.find(text, at + 1)) {
        const bool starts = at == 0 || !(std::isalnum(static_cast<unsigned char>(message[at - 1])) ||
                                         message[at - 1] == '_' || message[at - 1] == '.');
        const std::size_t end = at + text.size();
        const bool ends = end == message.size() ||
                          !(std::isalnum(static_cast<unsigned char>(message[end])) || message[end] == '_');
        if (starts && ends) return at;
      }
      return std::string_view::npos;
    };
    for (const auto& row : rows_) {
      std::size_t at = owner_.empty() ? std::string_view::npos : first_at(owner_ + "." + row.name);
      if (owner_.empty() || row.name.find('.') != std::string::npos) at = std::min(at, first_at(row.name));
      if (at == std::string_view::npos) continue;
      if (at < best_at || (at == best_at && row.name.size() > best_length)) {
        best = &row;
        best_at = at;
        best_length = row.name.size();
      }
    }
    return best;
  }

 private:
  std::string owner_;
  std::vector<Row> rows_;
};

}  // namespace facecap::core
