#include "core/speech/viseme_map.h"

#include <algorithm>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/json_text.h"

namespace facecap::core {
namespace {

using nlohmann::json;

constexpr std::string_view kIpaLength = "\xCB\x90";  // U+02D0 ː

std::string Upper(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  }
  return out;
}

bool EndsWith(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

// Thrown from the loader with the JSON path of the bad entry; the file is added by Load().
[[noreturn]] void Bad(const std::string& path, const std::string& entry, const std::string& what) {
  throw FormatError(path, FormatError::Position{}, entry + ": " + what);
}

const json& Member(const json& object, const char* key, const std::string& path, const std::string& entry) {
  if (!object.is_object()) Bad(path, entry, "expected a JSON object");
  const auto it = object.find(key);
  if (it == object.end()) Bad(path, entry, fmt::format("missing \"{}\"", key));
  return *it;
}

std::string String(const json& value, const std::string& path, const std::string& entry) {
  if (!value.is_string()) Bad(path, entry, "expected a string");
  return value.get<std::string>();
}

}  // namespace

const char* ToString(PhoneSet set) {
  switch (set) {
    case PhoneSet::kEspeakSwedish: return "espeak-sv";
    case PhoneSet::kSampaSwedish: return "sampa-sv";
    case PhoneSet::kIpa: return "ipa";
    case PhoneSet::kArpabet: return "arpabet";
  }
  return "?";
}

std::optional<PhoneSet> ParsePhoneSet(std::string_view text) {
  const std::string wanted = Upper(text);
  for (const PhoneSet set : kAllPhoneSets) {
    if (Upper(ToString(set)) == wanted) return set;
  }
  return std::nullopt;
}

VisemeMap VisemeMap::Load(const std::filesystem::path& file) {
  const std::string path = file.string();
  const json root = io::ParseJson(io::ReadFileBytes(file), path);  // refuses FIFOs and devices

  VisemeMap map;
  map.source_ = file;
  if (!root.is_object()) Bad(path, "(root)", "expected a JSON object");
  if (root.value("format", std::string()) != "facecap-viseme-map") {
    Bad(path, "format", "expected \"facecap-viseme-map\"");
  }
  if (!root.contains("version") || root["version"] != 1) Bad(path, "version", "expected 1 (the only known version)");

  const json& classes = Member(root, "classes", path, "(root)");
  if (!classes.is_array() || classes.empty()) Bad(path, "classes", "expected a non-empty array");
  for (std::size_t i = 0; i < classes.size(); ++i) {
    const std::string entry = fmt::format("classes[{}]", i);
    ClassInfo info;
    info.name = String(Member(classes[i], "name", path, entry), path, entry + ".name");
    if (info.name.empty()) Bad(path, entry + ".name", "must not be empty");
    if (map.FindClass(info.name)) Bad(path, entry, fmt::format("class name \"{}\" is used twice", info.name));
    if (classes[i].contains("mpeg4")) {
      const json& mpeg4 = classes[i]["mpeg4"];
      if (!mpeg4.is_number_integer() || mpeg4.get<int>() < 0 || mpeg4.get<int>() > 14) {
        Bad(path, entry + ".mpeg4", "must be an MPEG-4 viseme number 0..14");
      }
      info.mpeg4 = mpeg4.get<int>();
    }
    info.avatar = String(Member(classes[i], "avatar", path, entry), path, entry + ".avatar");
    if (std::find(kAvatarVisemes.begin(), kAvatarVisemes.end(), info.avatar) == kAvatarVisemes.end()) {
      Bad(path, entry + ".avatar", fmt::format("\"{}\" is not one of sil PP FF TH DD kk CH SS nn RR aa E I O U",
                                               info.avatar));
    }
    map.classes_.push_back(std::move(info));
  }

  const std::string silence = String(Member(root, "silence_class", path, "(root)"), path, "silence_class");
  const auto silence_index = map.FindClass(silence);
  if (!silence_index) Bad(path, "silence_class", fmt::format("\"{}\" is not a class", silence));
  map.silence_class_ = *silence_index;

  const json& sets = Member(root, "phone_sets", path, "(root)");
  for (const PhoneSet set : kAllPhoneSets) {
    const std::string set_entry = fmt::format("phone_sets.{}", ToString(set));
    const json& node = Member(sets, ToString(set), path, "phone_sets");
    Table& table = map.tables_[static_cast<std::size_t>(set)];
    if (node.contains("normalise")) {
      const json& normalise = node["normalise"];
      const std::string entry = set_entry + ".normalise";
      if (!normalise.is_object()) Bad(path, entry, "expected a JSON object");
      if (normalise.contains("strip")) {
        if (!normalise["strip"].is_array()) Bad(path, entry + ".strip", "expected an array of strings");
        for (const json& s : normalise["strip"]) table.normalise.strip.push_back(String(s, path, entry + ".strip"));
      }
      table.normalise.strip_trailing_digits = normalise.value("strip_trailing_digits", false);
      table.normalise.case_insensitive = normalise.value("case_insensitive", false);
      table.normalise.length_fallback = normalise.value("length_fallback", false);
    }
    const json& entries = Member(node, "map", path, set_entry);
    if (!entries.is_array()) Bad(path, set_entry + ".map", "expected an array");
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const std::string entry = fmt::format("{}.map[{}]", set_entry, i);
      const std::string target = String(Member(entries[i], "class", path, entry), path, entry + ".class");
      const auto class_index = map.FindClass(target);
      if (!class_index) Bad(path, entry, fmt::format("target class \"{}\" is not defined in \"classes\"", target));
      const json& phones = Member(entries[i], "phones", path, entry);
      if (!phones.is_array()) Bad(path, entry + ".phones", "expected an array of strings");
      for (const json& phone_json : phones) {
        const std::string phone = String(phone_json, path, entry + ".phones");
        if (phone.empty()) Bad(path, entry, "empty phone name");
        const std::string key = table.normalise.case_insensitive ? Upper(phone) : phone;
        const auto [it, inserted] = table.phones.emplace(key, *class_index);
        if (!inserted) {
          Bad(path, entry, fmt::format("phone \"{}\" is already mapped (to \"{}\") in phone set {}", phone,
                                       map.classes_[static_cast<std::size_t>(it->second)].name, ToString(set)));
        }
      }
    }
  }
  return map;
}

VisemeMap VisemeMap::Default() { return Load(DataFile("visemes/swedish25.json")); }

const std::string& VisemeMap::class_name(int index) const {
  FACECAP_CHECK(index >= 0 && index < class_count());
  return classes_[static_cast<std::size_t>(index)].name;
}

std::optional<int> VisemeMap::FindClass(std::string_view name) const {
  for (std::size_t i = 0; i < classes_.size(); ++i) {
    if (classes_[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> VisemeMap::Lookup(PhoneSet set, std::string_view phone) const {
  const Table& t = table(set);
  const auto find = [&t](const std::string& key) -> std::optional<int> {
    const auto it = t.phones.find(key);
    return it == t.phones.end() ? std::nullopt : std::optional<int>(it->second);
  };
  std::string key = t.normalise.case_insensitive ? Upper(phone) : std::string(phone);
  if (auto hit = find(key)) return hit;

  // Normalised: stress marks (and surrounding blanks) removed, then ARPAbet stress digits.
  for (const std::string& mark : t.normalise.strip) {
    for (auto at = key.find(mark); !mark.empty() && at != std::string::npos; at = key.find(mark)) key.erase(at, mark.size());
  }
  while (!key.empty() && (key.back() == ' ' || key.back() == '\t')) key.pop_back();
  while (!key.empty() && (key.front() == ' ' || key.front() == '\t')) key.erase(0, 1);
  if (t.normalise.strip_trailing_digits) {
    while (key.size() > 1 && key.back() >= '0' && key.back() <= '9') key.pop_back();
  }
  if (key.empty()) return std::nullopt;
  if (auto hit = find(key)) return hit;
  if (!t.normalise.length_fallback) return std::nullopt;

  // Length-insensitive: geminates and unlisted short/long variants fall back to their partner.
  for (const std::string_view mark : {std::string_view(":"), kIpaLength}) {
    if (EndsWith(key, mark) && key.size() > mark.size()) return find(key.substr(0, key.size() - mark.size()));
  }
  if (auto hit = find(key + ":")) return hit;
  return find(key + std::string(kIpaLength));
}

std::vector<std::string> VisemeMap::UnknownPhones(PhoneSet set, const std::vector<std::string>& phones) const {
  std::vector<std::string> unknown;
  std::set<std::string, std::less<>> seen;
  for (const std::string& phone : phones) {
    if (Lookup(set, phone) || !seen.insert(phone).second) continue;
    unknown.push_back(phone);
  }
  return unknown;
}

std::optional<int> VisemeMap::ToMpeg4Viseme(int class_index) const {
  if (class_index < 0 || class_index >= class_count()) return std::nullopt;
  return classes_[static_cast<std::size_t>(class_index)].mpeg4;
}

std::string VisemeMap::ToAvatarViseme(int class_index) const {
  if (class_index < 0 || class_index >= class_count()) return "sil";
  return classes_[static_cast<std::size_t>(class_index)].avatar;
}

}  // namespace facecap::core
