#pragma once
// The seven emotions of the corpus (the paper's six plus neutral).
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace facecap::core {

enum class Emotion { kNeutral, kHappy, kSad, kSurprised, kDisgusted, kAfraid, kAngry };

inline constexpr std::array<Emotion, 7> kAllEmotions = {Emotion::kNeutral,   Emotion::kHappy,  Emotion::kSad,
                                                       Emotion::kSurprised, Emotion::kDisgusted,
                                                       Emotion::kAfraid,    Emotion::kAngry};

const char* ToString(Emotion emotion);  // "neutral", "happy", …
// Case-insensitive; nullopt for anything else.
std::optional<Emotion> ParseEmotion(std::string_view text);

}  // namespace facecap::core
