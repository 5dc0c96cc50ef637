#pragma once
// The corpus export: prepared takes (head frame, FAPs and labels done) written as one HDF5 file
// for training, plus .fap and CSV views for other tools. The format is documented in
// docs/corpus-format.md.
//
// Every take passed in must have `head` (markers in the head frame), `head_pose` (frames × 12),
// `faps` (frames × 38, the MarkerFapIds() order) and `labels` with "phones" and "visemes" tiers,
// all with the same frame count; otherwise the writers throw Error("take <id>, export: …") before
// anything is written. All writers replace their outputs atomically (temporary file + rename), so
// a failed export leaves the previous files untouched.
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "prep/prep_take.h"

namespace facecap::prep {

struct ExportOptions {
  // Sentences per emotion held out for testing. An emotion with fewer sentences keeps at least
  // one for training: it gets min(test_sentences_per_emotion, sentences − 1) test sentences.
  int test_sentences_per_emotion = 10;
  std::uint64_t split_seed = 1;

  // Throws OptionsError naming the field: test_sentences_per_emotion must be >= 0.
  void Check() const;
};

// The train/test split, by sentence: within each emotion the distinct sentence ids are ranked by
// a 64-bit hash of (split_seed, sentence id) and the lowest-ranked ones are "test", the rest
// "train"; every take of a (sentence, emotion) gets the same split. Because the rank depends on the
// sentence id alone, emotions that recorded the same sentences hold out the same sentences, and
// the split does not change when takes are added in another order. Sentence and emotion come from
// take.json ("sentence_id", "emotion"), else from the take id "<sentence>-<emotion>-<n>".
// Returns take id → "train" | "test".
std::map<std::string, std::string> AssignSplits(const std::vector<const PrepTake*>& takes, const ExportOptions& options);

// Writes the HDF5 corpus to `out` (HDF5 C API; see docs/corpus-format.md). Throws Error for takes
// that are not ready (above) or mixed frame rates / marker sets, IoError when the file cannot be
// written (the HDF5 reason included).
void WriteCorpusH5(const std::filesystem::path& out, const SessionContext& context,
                   const std::vector<const PrepTake*>& takes, const ExportOptions& options);

// One MPEG-4 .fap file per take, `<dir>/<take-id>.fap`: the 38 marker FAPs (FAPU, rounded by the
// format) sent in every frame where they are known; frames with a missing value leave that FAP's
// mask bit 0. Creates `dir`.
void WriteFapFiles(const std::filesystem::path& dir, const SessionContext& context,
                   const std::vector<const PrepTake*>& takes, const ExportOptions& options);

// Per take `<dir>/<take-id>.csv` with `frame,time_s,fap3,…,fap60` (frame = 0-based row, time in
// take time, missing values as empty fields), and `<dir>/utterances.csv` with
// `id,emotion,sentence,split,frames`. Creates `dir`.
void WriteCorpusCsv(const std::filesystem::path& dir, const SessionContext& context,
                    const std::vector<const PrepTake*>& takes, const ExportOptions& options);

}  // namespace facecap::prep
