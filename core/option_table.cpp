#include "core/option_table.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/json_text.h"

namespace facecap::core {
namespace {

// Numbers as a person writes them: 1, 0.05, 1e-07 (shortest text that reads back the same).
std::string FormatNumber(double value) {
  if (std::isfinite(value) && value == std::round(value) && std::abs(value) < 1e15)
    return std::to_string(static_cast<long long>(value));
  char text[32];
  const auto result = std::to_chars(text, text + sizeof text, value);
  return std::string(text, result.ptr);
}

std::string JoinChoices(const std::vector<std::string>& choices) {
  std::string text;
  for (std::size_t i = 0; i < choices.size(); ++i) text += (i ? ", " : "") + choices[i];
  return text;
}

std::string Trimmed(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return {};
  return text.substr(first, text.find_last_not_of(" \t") - first + 1);
}

}  // namespace

const char* ToString(OptionKind kind) {
  switch (kind) {
    case OptionKind::kBool: return "bool";
    case OptionKind::kInt: return "int";
    case OptionKind::kDouble: return "double";
    case OptionKind::kString: return "string";
    case OptionKind::kEnum: return "enum";
    case OptionKind::kList: return "list";
  }
  return "?";
}

std::string OptionSpec::Expected() const {
  std::string text;
  switch (kind) {
    case OptionKind::kBool: text = "true or false"; break;
    case OptionKind::kString: text = "a string"; break;
    case OptionKind::kEnum: text = "one of " + JoinChoices(choices); break;
    case OptionKind::kList:
      text = choices.empty() ? "a list of strings" : "a list of " + JoinChoices(choices);
      break;
    case OptionKind::kInt:
    case OptionKind::kDouble: {
      text = kind == OptionKind::kInt ? "an integer" : "a number";
      if (lower && upper)
        text += std::string(" in ") + (lower->inclusive ? "[" : "(") + FormatNumber(lower->value) + ", " +
                FormatNumber(upper->value) + (upper->inclusive ? "]" : ")");
      else if (lower)
        text += (lower->inclusive ? " >= " : " > ") + FormatNumber(lower->value);
      else if (upper)
        text += (upper->inclusive ? " <= " : " < ") + FormatNumber(upper->value);
      break;
    }
  }
  if (nullable) text += " (or null: " + (null_meaning.empty() ? std::string("unset") : null_meaning) + ")";
  return text;
}

std::string OptionSpec::Violation(const nlohmann::json& value) const {
  if (nullable && value.is_null()) return {};
  const std::string expected = "expected " + Expected() + ", got " + value.dump();
  switch (kind) {
    case OptionKind::kBool:
      return value.is_boolean() ? std::string() : expected;
    case OptionKind::kString:
      return value.is_string() ? std::string() : expected;
    case OptionKind::kEnum:
      if (!value.is_string() || std::find(choices.begin(), choices.end(), value.get<std::string>()) == choices.end())
        return expected;
      return {};
    case OptionKind::kList:
      if (!value.is_array()) return expected;
      for (const auto& item : value)
        if (!item.is_string() ||
            (!choices.empty() && std::find(choices.begin(), choices.end(), item.get<std::string>()) == choices.end()))
          return expected;
      return {};
    case OptionKind::kInt:
    case OptionKind::kDouble: {
      if (kind == OptionKind::kInt ? !value.is_number_integer() : !value.is_number()) return expected;
      // Integers are compared exactly enough as doubles: the ranges are small.
      const double v = value.get<double>();
      if (!std::isfinite(v)) return expected;
      if (lower && (lower->inclusive ? v < lower->value : v <= lower->value)) return expected;
      if (upper && (upper->inclusive ? v > upper->value : v >= upper->value)) return expected;
      // An int field takes what an int holds; 64-bit fields (a seed) what they hold.
      if (kind == OptionKind::kInt && !wide &&
          (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()))
        return expected;
      return {};
    }
  }
  return expected;
}

nlohmann::json OptionSpec::ParseText(const std::string& raw, const std::string& where) const {
  const std::string text = Trimmed(raw);
  const auto fail = [&]() -> nlohmann::json {
    throw OptionsError(where + ": expected " + Expected() + ", got \"" + raw + "\"");
  };
  if (nullable && (text.empty() || text == "null" || text == "none")) return nullptr;
  nlohmann::json value;
  switch (kind) {
    case OptionKind::kBool: {
      std::string lower_text = text;
      for (char& c : lower_text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (lower_text == "true" || lower_text == "1" || lower_text == "yes" || lower_text == "on") value = true;
      else if (lower_text == "false" || lower_text == "0" || lower_text == "no" || lower_text == "off") value = false;
      else return fail();
      break;
    }
    case OptionKind::kString:
    case OptionKind::kEnum:
      value = raw;  // a string keeps its spaces
      break;
    case OptionKind::kList: {
      value = nlohmann::json::array();
      std::stringstream stream(raw);
      for (std::string item; std::getline(stream, item, ',');)
        if (!Trimmed(item).empty()) value.push_back(Trimmed(item));
      break;
    }
    case OptionKind::kInt: {
      long long parsed = 0;
      const auto result = std::from_chars(text.data(), text.data() + text.size(), parsed);
      if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size()) return fail();
      value = parsed;
      break;
    }
    case OptionKind::kDouble: {
      double parsed = 0;
      const auto result = std::from_chars(text.data(), text.data() + text.size(), parsed);
      if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size()) return fail();
      value = parsed;
      break;
    }
  }
  if (!Violation(value).empty()) fail();
  return value;
}

std::string OptionSpec::FormatValue(const nlohmann::json& value) {
  if (value.is_null()) return {};
  if (value.is_boolean()) return value.get<bool>() ? "true" : "false";
  if (value.is_number_integer()) return value.dump();
  if (value.is_number()) return FormatNumber(value.get<double>());
  if (value.is_string()) return value.get<std::string>();
  if (value.is_array()) {
    std::string text;
    for (std::size_t i = 0; i < value.size(); ++i) text += (i ? "," : "") + FormatValue(value[i]);
    return text;
  }
  return value.dump();
}

std::string OptionSpec::RuleText() const {
  std::string rule;
  if (kind == OptionKind::kInt || kind == OptionKind::kDouble) {
    const std::string expected = Expected();
    const std::string number = kind == OptionKind::kInt ? "an integer" : "a number";
    // "a number >= 0" → ">= 0"; without a range nothing.
    std::string range = expected.substr(number.size());
    if (nullable) range = range.substr(0, range.find(" (or null"));
    rule = Trimmed(range);
  } else if (kind == OptionKind::kEnum) {
    rule = "one of " + JoinChoices(choices);
  } else if (kind == OptionKind::kList && !choices.empty()) {
    rule = "any of " + JoinChoices(choices);
  }
  std::string text = unit;
  if (!rule.empty()) text += (text.empty() ? "" : "; ") + rule;
  if (nullable) text += (text.empty() ? "" : "; ") + std::string("empty = ") + (null_meaning.empty() ? "unset" : null_meaning);
  return text;
}

namespace option_detail {

std::vector<std::string> SplitName(const std::string& name) {
  std::vector<std::string> parts;
  std::stringstream stream(name);
  for (std::string part; std::getline(stream, part, '.');) parts.push_back(part);
  return parts;
}

void ThrowConfigError(const std::string& source, const std::string& why) { throw OptionsError(source + ": " + why); }

namespace {
void Flatten(const nlohmann::json& object, const std::string& prefix, const std::set<std::string>& names,
             const std::string& source, std::vector<std::pair<std::string, nlohmann::json>>& out) {
  for (const auto& [key, value] : object.items()) {
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    if (value.is_object() && !names.count(name))
      Flatten(value, name, names, source, out);
    else
      out.emplace_back(name, value);
  }
}
}  // namespace

std::vector<std::pair<std::string, nlohmann::json>> FlattenConfig(const nlohmann::json& config,
                                                                  const std::set<std::string>& names,
                                                                  const std::string& source) {
  if (!config.is_object())
    ThrowConfigError(source, "expected a JSON object of option names and values (docs/options.md), got " +
                                 std::string(config.type_name()));
  std::vector<std::pair<std::string, nlohmann::json>> out;
  Flatten(config, "", names, source, out);
  return out;
}

std::string NearestName(const std::string& key, const std::set<std::string>& names) {
  // Levenshtein distance; a suggestion only when it is a small share of the key.
  auto distance = [](const std::string& a, const std::string& b) {
    std::vector<std::size_t> row(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
      std::size_t diagonal = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= b.size(); ++j) {
        const std::size_t above = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
        diagonal = above;
      }
    }
    return row[b.size()];
  };
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(3, key.size() / 4) + 1;
  for (const auto& name : names) {
    const std::size_t d = distance(key, name);
    // A key without its prefix ("max_gap_s" for "gap_fill.max_gap_s") is suggested too.
    const bool suffix = name.size() > key.size() && name.compare(name.size() - key.size(), key.size(), key) == 0 &&
                        name[name.size() - key.size() - 1] == '.';
    if (suffix) return name;
    if (d < best_distance) {
      best = name;
      best_distance = d;
    }
  }
  return best;
}

nlohmann::json ReadConfigFile(const std::filesystem::path& path) {
  return io::ParseJson(io::ReadFileBytes(path), path.string());
}

}  // namespace option_detail
}  // namespace facecap::core
