// libFuzzer target: the corpus.h5 reader (prep::ReadCorpusBytes) on arbitrary bytes. Whatever they
// are, it returns a corpus whose utterances have the shapes the root attributes promise, or throws
// a facecap::Error (FormatError for anything malformed): never a crash, and never an allocation
// beyond what the bytes hold (libFuzzer's -rss_limit_mb catches those).
//
// Seeds (tests/fuzz/corpus/corpus_reader/) are corpora our exporter wrote through
// tests/prep/tiny_corpus.h: the default tiny corpus, one utterance without /fap_map, ten
// utterances (several symbol table nodes), and one edited afterwards with libhdf5 (an attribute
// replaced, a dataset rewritten as float64: deleted messages, continuation chunks).
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "prep/corpus_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const facecap::prep::Corpus corpus = facecap::prep::ReadCorpusBytes(bytes, "fuzz.h5");
    const auto markers = static_cast<Eigen::Index>(corpus.marker_names.size());
    for (const auto& u : corpus.utterances) {
      if (u.faps.rows() == 0 || u.faps.cols() != 38 || u.markers.rows() != u.faps.rows() ||
          u.markers.cols() != 3 * markers || u.flags.size() != static_cast<std::size_t>(u.faps.rows() * markers) ||
          u.viseme_class.size() != u.visemes.size())
        __builtin_trap();
    }
  } catch (const facecap::Error&) {
  }
  return 0;
}
