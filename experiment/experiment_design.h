#pragma once
// A perceptual test of the talking head (the paper's §6, docs/experiment.md): what is asked
// (ExperimentDesign), the stimuli that were made for it and the listeners it was made for
// (Experiment, stored as EXP/design.json), and where its files lie in the EXP folder.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace facecap::experiment {

inline constexpr const char* kDesignFormat = "facecap-experiment";
inline constexpr int kDesignVersion = 1;

struct ExperimentDesign {
  std::filesystem::path models_dir;   // one model file per emotion (facecap train's *.json)
  std::filesystem::path corpus;       // empty: the corpus the models were trained on
  std::filesystem::path session;      // empty: the corpus's folder (where prep writes corpus.h5)
  // Sentence ids of the corpus (s001 …): each is timed and voiced by its neutral recording.
  std::vector<std::string> sentences;
  // New sentences spoken by espeak-ng's neutral voice (timing and audio), ids t1, t2, …
  std::vector<std::string> texts;
  std::vector<std::string> emotions;  // the stimuli's emotions: one model each
  std::vector<std::string> answers = {"happy", "angry", "sad", "neutral"};  // the forced choice
  int repetitions = 1;                // every listener sees every stimulus this many times
  bool replay_allowed = true;         // a listener may play a stimulus again before answering
  int listeners = 1;                  // orders made for listeners L01 … L<listeners>
  std::uint64_t seed = 1;             // the orders' seed
  int width = 640, height = 480;      // video size (even)

  // Throws OptionsError naming the field: models_dir set; at least one sentence or text;
  // sentence ids, emotions and answers non-empty, unique and made of [A-Za-z0-9_+-] (they are CSV
  // fields and file names); at least two answers; repetitions in [1, 100]; listeners in
  // [1, 1000]; width and height even in [16, 4096].
  void Check() const;
};

// One video of the test: a sentence synthesised in an emotion, with the sentence's neutral audio.
struct Stimulus {
  std::string id;         // "<sentence>-<emotion>"
  std::string sentence;   // sentence id
  std::string text;
  std::string emotion;    // the model that made it (the right answer)
  std::string video;      // EXP-relative: stimuli/<id>.mp4
  std::string fap;        // EXP-relative: stimuli/<id>.fap (what the video plays)
  std::string audio;      // EXP-relative: audio/<sentence>.wav, mono, the neutral speech
  std::int64_t frames = 0;
  double fps = 0.0;
  double duration_s() const { return fps > 0 ? static_cast<double>(frames) / fps : 0.0; }
};

// Where a sentence's timing and sound came from (for the record).
struct SentenceSource {
  std::string id, text;
  std::string timing;  // e.g. "corpus utterance s001-neutral-1" or "espeak-ng"
  std::string audio;   // e.g. "takes/s001-neutral-1/audio.wav channel 0" or "espeak-ng"
};

// The objective classifier's labels for the stimuli (training/emotion_classifier.h), made from the
// same FAP streams the videos play.
struct ObjectiveLabels {
  std::string classifier;               // its one-line description
  std::vector<std::string> classes;     // what it can answer
  int training_utterances = 0;          // recorded test-split utterances it learnt from
  std::vector<std::string> predicted;   // one per stimulus, in stimuli order
};

struct Experiment {
  ExperimentDesign design;
  std::string created_utc;
  std::vector<SentenceSource> sentences;
  std::vector<Stimulus> stimuli;
  std::vector<std::string> listener_ids;  // each has orders/<id>.csv
  std::optional<ObjectiveLabels> objective;
  std::string objective_note;             // why there are no objective labels, when there are none

  const Stimulus* FindStimulus(const std::string& id) const;
};

// File layout of an experiment folder.
std::filesystem::path DesignPath(const std::filesystem::path& exp);
std::filesystem::path OrderPath(const std::filesystem::path& exp, const std::string& listener);
std::filesystem::path AnswersDir(const std::filesystem::path& exp);
std::filesystem::path AnswersPath(const std::filesystem::path& exp, const std::string& listener);

// "L01", "L02", … (width 2, wider past 99).
std::string ListenerId(int index_from_1, int listeners);

// Name rule shared by sentence ids, emotions, answers and listener ids.
bool IsPlainName(const std::string& name);

// design.json (docs/experiment.md), written atomically.
std::string ExperimentToJson(const Experiment& experiment);
void SaveExperiment(const Experiment& experiment, const std::filesystem::path& exp);
// Throws IoError when EXP/design.json cannot be read, FormatError naming the file and the field
// for anything malformed (another format or a newer version, missing fields, a stimulus whose
// emotion or sentence is not in the design, objective labels of another count).
Experiment ExperimentFromJson(const std::string& text, const std::string& source);
Experiment LoadExperiment(const std::filesystem::path& exp);

}  // namespace facecap::experiment
