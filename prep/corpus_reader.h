#pragma once
// Reading the HDF5 training corpus written by WriteCorpusH5 (docs/corpus-format.md) back into
// memory, validated: every utterance's datasets have the shapes the root attributes promise, every
// label tier covers the utterance, viseme labels are classes of the corpus. Training, evaluation
// and the studio read corpora through this one function.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "core/mpeg4/fap_map.h"
#include "core/mpeg4/fapu.h"

namespace facecap::prep {

struct CorpusSegment {
  double start_s = 0.0;
  double end_s = 0.0;
  std::string label;
};

struct CorpusUtterance {
  std::string id;  // the take id
  std::string emotion, sentence_id, text;
  std::string split;  // "train" | "test"
  Eigen::MatrixXd faps;  // frames × 38 (FAPU, NaN = missing), columns in Corpus::fap_ids order
  // frames × 3·markers, head frame mm, NaN = missing (empty when read without markers).
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> markers;
  std::vector<std::uint8_t> flags;  // frames × markers, core::SampleFlag bits (empty without markers)
  std::vector<CorpusSegment> phones, visemes, words;  // words may be empty
  std::vector<int> viseme_class;  // per visemes row: index into Corpus::viseme_classes
  std::int64_t frames() const { return faps.rows(); }
};

// The corpus's /fap_map group: the session's marker → FAP map (eq. 1).
struct CorpusFapMap {
  std::vector<std::string> marker_names;  // facial markers, the map's column order (x y z each)
  std::string layout;
  Eigen::MatrixXd m;   // 38 × 3n
  Eigen::VectorXd x0;  // 3n, neutral face, head frame mm
  Eigen::VectorXd f0;  // 38
  // A core::FapMap over these matrices with the given FAPU.
  core::FapMap ToFapMap(const core::Fapu& fapu) const;
};

struct Corpus {
  std::filesystem::path path;
  int version = 0;
  double fps = 0.0;
  std::vector<int> fap_ids;
  std::vector<std::string> marker_names;
  std::vector<std::string> viseme_classes;  // silence first
  std::string session;
  std::optional<core::Fapu> fapu;
  std::optional<CorpusFapMap> fap_map;     // absent in corpora written before it existed
  std::vector<CorpusUtterance> utterances;  // sorted by id

  // Distinct emotions in first-seen order of the sorted utterances.
  std::vector<std::string> Emotions() const;
  std::vector<const CorpusUtterance*> Select(const std::string& emotion, const std::string& split) const;
};

struct CorpusReadOptions {
  bool markers = true;  // read markers and flags (the bulk of the file)
  std::optional<std::string> emotion;  // read only this emotion's utterances
};

// Throws IoError when the file cannot be opened or read, FormatError(path, …) naming the HDF5
// object (e.g. "/utterances/s001-happy-1/faps") and what was expected for anything malformed: not
// an HDF5 file of the corpus writer's kind (prep/h5_file.h), damaged HDF5 structures, a wrong format
// name or a newer version, missing attributes, datasets of the wrong type, rank or size (or with
// no data stored), NaN/inverted label times, tiers that do not cover the frames, viseme labels
// outside viseme_classes, an unknown split. What it allocates is bounded by the file's size: every
// declared size is checked against the bytes that hold it before memory is reserved for it.
Corpus ReadCorpus(const std::filesystem::path& path, const CorpusReadOptions& options = {});
// The same from a corpus file's bytes in memory (e.g. the fuzz target); `name` is the file name
// used in errors.
Corpus ReadCorpusBytes(std::string_view bytes, const std::string& name, const CorpusReadOptions& options = {});

}  // namespace facecap::prep
