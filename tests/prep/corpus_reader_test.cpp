// Reading corpus.h5 back (prep::ReadCorpus): what the pipeline wrote comes back — checked against
// the CSV view written in the same run — and broken files (not HDF5, truncated, another version,
// missing attributes, datasets of the wrong shape, unknown viseme labels) give a FormatError that
// names the file and the HDF5 object instead of crashing.
#include <hdf5.h>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/mpeg4/fap_table.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "sim/simulator.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

class CorpusReader : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    sim::Simulate(SmallSession(dir_->path() / "s", 3, {core::Emotion::kNeutral, core::Emotion::kHappy}, Seed()));
    prep::PrepOptions options;
    options.export_split.test_sentences_per_emotion = 1;
    options.export_csv = true;
    options.export_dir = dir_->path() / "export";
    prep::RunPrep(dir_->path() / "s", options);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Corpus() { return dir_->path() / "s" / "corpus.h5"; }

  // A copy of the corpus changed through the HDF5 C API.
  static fs::path Broken(const std::string& name, const std::function<void(hid_t)>& edit) {
    const fs::path copy = dir_->path() / (name + ".h5");
    fs::copy_file(Corpus(), copy, fs::copy_options::overwrite_existing);
    const hid_t file = H5Fopen(copy.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    EXPECT_GE(file, 0);
    edit(file);
    H5Fclose(file);
    return copy;
  }
  static TempDir* dir_;
};
TempDir* CorpusReader::dir_ = nullptr;

TEST_F(CorpusReader, ReturnsWhatThePipelineWrote) {
  const prep::Corpus corpus = prep::ReadCorpus(Corpus());
  EXPECT_EQ(corpus.version, 1);
  EXPECT_DOUBLE_EQ(corpus.fps, 60.0);
  EXPECT_EQ(corpus.fap_ids, core::MarkerFapIds());
  EXPECT_EQ(corpus.marker_names.size(), 29u);
  ASSERT_EQ(corpus.viseme_classes.size(), 25u);
  ASSERT_TRUE(corpus.fapu.has_value());
  EXPECT_GT(corpus.fapu->mw0, 30);
  ASSERT_TRUE(corpus.fap_map.has_value());
  EXPECT_EQ(corpus.fap_map->m.rows(), 38);
  EXPECT_EQ(corpus.fap_map->m.cols(), 3 * static_cast<Eigen::Index>(corpus.fap_map->marker_names.size()));
  EXPECT_EQ(corpus.fap_map->layout.rfind("paper29", 0), 0u) << corpus.fap_map->layout;
  ASSERT_EQ(corpus.utterances.size(), 6u);
  EXPECT_EQ(corpus.Emotions(), (std::vector<std::string>{"happy", "neutral"}));
  EXPECT_EQ(corpus.Select("happy", "test").size(), 1u);
  EXPECT_EQ(corpus.Select("happy", "train").size(), 2u);
  for (const auto& u : corpus.utterances) {
    SCOPED_TRACE(u.id);
    const Csv csv = ReadCsv(dir_->path() / "export" / "csv" / (u.id + ".csv"));
    ASSERT_EQ(csv.values.rows(), u.frames());
    int compared = 0;
    for (Eigen::Index f = 0; f < u.frames(); ++f)
      for (Eigen::Index k = 0; k < 38; ++k) {
        const double expected = csv.values(f, k + 2);  // frame, time_s, then the FAPs
        if (std::isnan(expected)) {
          EXPECT_TRUE(std::isnan(u.faps(f, k)));
          continue;
        }
        EXPECT_NEAR(u.faps(f, k), expected, 1e-5 * std::max(1.0, std::abs(expected)));  // float32 in the file
        ++compared;
      }
    EXPECT_GT(compared, 38 * u.frames() / 2);
    EXPECT_EQ(u.markers.rows(), u.frames());
    EXPECT_EQ(u.flags.size(), static_cast<std::size_t>(u.frames()) * 29);
    ASSERT_EQ(u.visemes.size(), u.phones.size());
    ASSERT_EQ(u.viseme_class.size(), u.visemes.size());
    for (std::size_t i = 0; i < u.visemes.size(); ++i)
      EXPECT_EQ(corpus.viseme_classes[static_cast<std::size_t>(u.viseme_class[i])], u.visemes[i].label);
    EXPECT_NEAR(u.visemes.back().end_s, static_cast<double>(u.frames()) / 60.0, 0.02);
    EXPECT_FALSE(u.words.empty());
  }
  // Without markers and for one emotion only.
  prep::CorpusReadOptions options;
  options.markers = false;
  options.emotion = "neutral";
  const prep::Corpus light = prep::ReadCorpus(Corpus(), options);
  ASSERT_EQ(light.utterances.size(), 3u);
  EXPECT_EQ(light.utterances.front().markers.size(), 0);
  EXPECT_EQ(light.utterances.front().faps, corpus.Select("neutral", "").front()->faps);
}

void ExpectFormatError(const fs::path& path, const std::string& needle) {
  try {
    prep::ReadCorpus(path);
    ADD_FAILURE() << "read " << path << " without complaint; expected " << needle;
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.filename().string()), std::string::npos) << e.what();
  }
}

void ReplaceIntAttribute(hid_t owner, const char* name, int value) {
  H5Adelete(owner, name);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(owner, name, H5T_NATIVE_INT, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attr, H5T_NATIVE_INT, &value);
  H5Aclose(attr);
  H5Sclose(space);
}

TEST_F(CorpusReader, BrokenFilesNameTheObject) {
  ExpectFormatError(Broken("newer", [](hid_t f) { ReplaceIntAttribute(f, "version", 2); }), "version");
  ExpectFormatError(Broken("no_fps", [](hid_t f) { H5Adelete(f, "fps"); }), "\"fps\"");
  const std::string first = prep::ReadCorpus(Corpus()).utterances.front().id;
  ExpectFormatError(Broken("no_split", [&](hid_t f) {
                      const hid_t g = H5Gopen2(f, ("utterances/" + first).c_str(), H5P_DEFAULT);
                      H5Adelete(g, "split");
                      H5Gclose(g);
                    }),
                    "/utterances/" + first);
  ExpectFormatError(Broken("short_faps", [&](hid_t f) {
                      const hid_t g = H5Gopen2(f, ("utterances/" + first).c_str(), H5P_DEFAULT);
                      H5Ldelete(g, "faps", H5P_DEFAULT);
                      const hsize_t dims[2] = {10, 37};
                      const hid_t space = H5Screate_simple(2, dims, nullptr);
                      const hid_t set = H5Dcreate2(g, "faps", H5T_IEEE_F32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
                      H5Dclose(set);
                      H5Sclose(space);
                      H5Gclose(g);
                    }),
                    "/utterances/" + first + "/faps: expected dimension 1 = 38, found 37");
  ExpectFormatError(Broken("no_visemes", [&](hid_t f) {
                      const hid_t g = H5Gopen2(f, ("utterances/" + first).c_str(), H5P_DEFAULT);
                      H5Ldelete(g, "visemes", H5P_DEFAULT);
                      H5Gclose(g);
                    }),
                    "visemes: missing label table");
  ExpectFormatError(Broken("few_classes", [](hid_t f) {
                      // Keep only "sil": every other viseme label becomes unknown.
                      H5Adelete(f, "viseme_classes");
                      const hid_t type = H5Tcopy(H5T_C_S1);
                      H5Tset_size(type, H5T_VARIABLE);
                      const hsize_t one = 1;
                      const hid_t space = H5Screate_simple(1, &one, nullptr);
                      const hid_t attr = H5Acreate2(f, "viseme_classes", type, space, H5P_DEFAULT, H5P_DEFAULT);
                      const char* names[] = {"sil"};
                      H5Awrite(attr, type, names);
                      H5Aclose(attr);
                      H5Sclose(space);
                      H5Tclose(type);
                    }),
                    "expected a viseme class of the corpus");
  const fs::path text = dir_->path() / "not.h5";
  WriteText(text, "this is not HDF5\n");
  ExpectFormatError(text, "an HDF5 file");
  const std::string bytes = ReadText(Corpus());
  const fs::path truncated = dir_->path() / "truncated.h5";
  WriteText(truncated, bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(prep::ReadCorpus(truncated), Error);
  EXPECT_THROW(prep::ReadCorpus(dir_->path() / "missing.h5"), IoError);
}

}  // namespace
}  // namespace facecap::test
