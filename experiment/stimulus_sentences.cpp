#include "experiment/stimulus_sentences.h"

#include <algorithm>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/session.h"
#include "core/speech/viseme_map.h"
#include "training/synthesis.h"
#include "training/synthesis_output.h"
#include "training/trainer.h"

namespace facecap::experiment {
namespace fs = std::filesystem;

TimedSentence SentenceFromCorpus(const prep::Corpus& corpus, const fs::path& session, const std::string& sentence_id) {
  const prep::CorpusUtterance* neutral = nullptr;
  std::vector<std::string> known;
  for (const char* split : {"test", "train"})
    for (const auto* u : corpus.Select("neutral", split)) {
      if (std::find(known.begin(), known.end(), u->sentence_id) == known.end()) known.push_back(u->sentence_id);
      if (!neutral && u->sentence_id == sentence_id) neutral = u;
    }
  if (!neutral) {
    std::sort(known.begin(), known.end());
    std::string list;
    for (const auto& id : known) list += (list.empty() ? "" : ", ") + id;
    throw Error("corpus " + corpus.path.string() + " has no neutral utterance of sentence " + sentence_id +
                " (the stimuli take its timing and audio from one); its neutral sentences: " + (list.empty() ? "none" : list));
  }
  TimedSentence sentence;
  sentence.source.id = sentence_id;
  sentence.source.text = neutral->text;
  sentence.source.timing = "corpus utterance " + neutral->id;
  sentence.segments = train::SegmentsOf(*neutral);
  sentence.frames = neutral->frames();

  const fs::path info_path = session / "session.json";
  if (!fs::exists(info_path))
    throw Error("the neutral audio of " + sentence_id + " is read from the session of corpus " + corpus.path.string() +
                ", but " + session.string() + " has no session.json (give the session folder with --session)");
  const core::SessionInfo info = core::SessionInfo::Load(info_path);
  const fs::path audio_path = session / "takes" / neutral->id / "audio.wav";
  if (!fs::exists(audio_path))
    throw Error("the neutral take " + neutral->id + " has no audio: " + audio_path.string() +
                " is missing (prep's sync stage cuts it from the session's recording)");
  const core::AudioTrack audio = io::ReadAudio(audio_path);
  if (info.speech_channel >= audio.channel_count())
    throw Error(audio_path.string() + " has " + std::to_string(audio.channel_count()) + " channel(s); the session's speech channel is " +
                std::to_string(info.speech_channel) + " (0-based)");
  sentence.speech = core::AudioTrack(1, audio.frame_count(), audio.rate_hz);
  sentence.speech.samples.col(0) = audio.samples.col(info.speech_channel);
  sentence.speech.channel_names = {"speech"};
  sentence.source.audio = "takes/" + neutral->id + "/audio.wav channel " + std::to_string(info.speech_channel);
  return sentence;
}

TimedSentence SentenceFromText(const train::Model& model, const std::string& text, const std::string& id) {
  const train::SpokenSequence spoken = train::SpeakText(model, text, core::SpeechOptions{}, core::VisemeMap::Default());
  TimedSentence sentence;
  sentence.source.id = id;
  sentence.source.text = text;
  sentence.source.timing = "espeak-ng";
  sentence.source.audio = "espeak-ng";
  sentence.segments = spoken.segments;
  sentence.frames = spoken.frames;
  sentence.speech = train::SynthesisAudio(spoken);
  return sentence;
}

}  // namespace facecap::experiment
