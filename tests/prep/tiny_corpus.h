#pragma once
// A tiny corpus.h5 written by our own exporter (prep::WriteCorpusH5) from hand-built prepared
// takes: tens of KB, every group, attribute and dataset kind of docs/corpus-format.md present
// (/fapu, /fap_map, per utterance faps/markers/head_pose/flags and the phones/visemes/words
// tables). For the hostile-input tests (byte mutations), the CLI tests and the fuzz seeds.
#include <cstdint>
#include <filesystem>
#include <string>

namespace facecap::test {

struct TinyCorpusOptions {
  // Alternating "neutral"/"happy", sentence s100, s100, s101, s101, …; the exporter holds one
  // sentence per emotion out for testing (none while an emotion has only one).
  int utterances = 2;
  int frames = 12;         // per utterance, at 60 Hz
  int markers = 3;         // all facial (they make up the /fap_map columns)
  bool fap_map = true;     // write /fap_map (and /fapu)
  std::uint64_t seed = 1;  // the FAP and marker values
};

// Writes the corpus to `path` (replacing it) and returns its size in bytes.
std::uintmax_t WriteTinyCorpus(const std::filesystem::path& path, const TinyCorpusOptions& options = {});

// The fill-value bomb: every utterance's faps, markers, head_pose and flags replaced (through
// libhdf5) by datasets of the same type declaring `rows` rows that were never written, so no
// storage is allocated and libhdf5 would hand out `rows` rows of fill values.
void DeclareRowsWithoutData(const std::filesystem::path& corpus, std::uint64_t rows);

// Damages the global heap object holding the string `text` (e.g. the root attribute format's
// "facecap-corpus"): its size field is set to `size` bytes. Returns the byte offset changed.
std::uint64_t DamageHeapStringSize(const std::filesystem::path& corpus, const std::string& text, std::uint64_t size);

}  // namespace facecap::test
