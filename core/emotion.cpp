#include "core/emotion.h"

#include "core/io/file_util.h"

namespace facecap::core {

const char* ToString(Emotion emotion) {
  switch (emotion) {
    case Emotion::kNeutral: return "neutral";
    case Emotion::kHappy: return "happy";
    case Emotion::kSad: return "sad";
    case Emotion::kSurprised: return "surprised";
    case Emotion::kDisgusted: return "disgusted";
    case Emotion::kAfraid: return "afraid";
    case Emotion::kAngry: return "angry";
  }
  return "neutral";
}

std::optional<Emotion> ParseEmotion(std::string_view text) {
  for (Emotion emotion : kAllEmotions)
    if (io::EqualsIgnoreCase(text, ToString(emotion))) return emotion;
  return std::nullopt;
}

}  // namespace facecap::core
