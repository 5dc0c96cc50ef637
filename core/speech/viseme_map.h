#pragma once
// Phone sets and the phone → viseme-class map (data/visemes/swedish25.json by default).
//
// A viseme class is a set of phones that look alike on the face. The default file defines the 25
// Swedish classes (silence plus 24) and, for each of four phone sets, which phones fall in which
// class; each class also names its nearest MPEG-4 viseme (0–14) and avatar viseme (the 15-name
// set sil PP FF TH DD kk CH SS nn RR aa E I O U) for export.
//
// File format (JSON):
//   { "format": "facecap-viseme-map", "version": 1, "silence_class": "sil",
//     "classes": [ {"name": "PBM", "mpeg4": 1, "avatar": "PP", "description": "…"}, … ],
//     "phone_sets": { "espeak-sv": { "normalise": {…}, "map": [ {"class": "PBM",
//                                                               "phones": ["p", "b", "m"]}, … ] },
//                     … } }
//   normalise (all optional, default off):
//     "strip": ["'", ","]        characters removed before the second lookup (stress marks)
//     "strip_trailing_digits": true   ARPAbet stress digits (AA1 → AA)
//     "case_insensitive": true   compare in ASCII upper case
//     "length_fallback": true    when still unknown, retry with the length mark (":" or "ː")
//                                removed, then added (k: → k, ʉ → ʉː)
#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace facecap::core {

enum class PhoneSet { kEspeakSwedish, kSampaSwedish, kIpa, kArpabet };

inline constexpr std::array<PhoneSet, 4> kAllPhoneSets = {PhoneSet::kEspeakSwedish, PhoneSet::kSampaSwedish,
                                                         PhoneSet::kIpa, PhoneSet::kArpabet};

const char* ToString(PhoneSet set);  // "espeak-sv", "sampa-sv", "ipa", "arpabet"
// Exact (case-insensitive) names as ToString gives them; nullopt for anything else.
std::optional<PhoneSet> ParsePhoneSet(std::string_view text);

// The 15 avatar viseme names, in their conventional order.
inline constexpr std::array<const char*, 15> kAvatarVisemes = {"sil", "PP", "FF", "TH", "DD", "kk", "CH", "SS",
                                                              "nn", "RR", "aa", "E",  "I",  "O",  "U"};

class VisemeMap {
 public:
  // Reads and validates a map file. Throws IoError when unreadable, FormatError (naming the file
  // and the offending entry, e.g. `phone_sets.ipa.map[3]: phone "ɧ" is already mapped`) when the
  // JSON is malformed, class names repeat, a target class is unknown, a phone is mapped twice in
  // one phone set, a phone set is missing, or mpeg4/avatar values are out of their sets.
  static VisemeMap Load(const std::filesystem::path& path);
  // Load(DataFile("visemes/swedish25.json")).
  static VisemeMap Default();

  int class_count() const { return static_cast<int>(classes_.size()); }
  // Requires 0 <= index < class_count().
  const std::string& class_name(int index) const;
  std::optional<int> FindClass(std::string_view name) const;
  int silence_class() const { return silence_class_; }

  // Class of `phone` in `set`: exact match first, then the file's normalisation (see above).
  std::optional<int> Lookup(PhoneSet set, std::string_view phone) const;
  // The distinct phones of `phones` that Lookup cannot place, in first-seen order.
  std::vector<std::string> UnknownPhones(PhoneSet set, const std::vector<std::string>& phones) const;

  // MPEG-4 viseme number (0 = none … 14 = U) of a class; nullopt when the file gives none or the
  // index is out of range.
  std::optional<int> ToMpeg4Viseme(int class_index) const;
  // Avatar viseme name (one of kAvatarVisemes); "sil" for an out-of-range index.
  std::string ToAvatarViseme(int class_index) const;

  const std::filesystem::path& source() const { return source_; }

 private:
  struct ClassInfo {
    std::string name;
    std::optional<int> mpeg4;
    std::string avatar;
  };
  struct Normalise {
    std::vector<std::string> strip;
    bool strip_trailing_digits = false;
    bool case_insensitive = false;
    bool length_fallback = false;
  };
  struct Table {
    Normalise normalise;
    std::map<std::string, int, std::less<>> phones;  // keys upper-cased when case_insensitive
  };
  const Table& table(PhoneSet set) const { return tables_[static_cast<std::size_t>(set)]; }

  std::filesystem::path source_;
  std::vector<ClassInfo> classes_;
  int silence_class_ = 0;
  std::array<Table, 4> tables_;
};

}  // namespace facecap::core
