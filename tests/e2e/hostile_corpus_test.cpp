// `facecap train` and `facecap eval` on hostile corpus.h5 files (issue 14), the real binary under
// an address-space limit: a corpus with one damaged global heap object (libhdf5 1.10 crashed on
// it with SIGSEGV) and the fill-value bomb (datasets declaring 3M rows with no data stored, which
// took gigabytes before failing). Both end with exit 1 and a message naming the file and the
// HDF5 object, no signal, and a small peak memory.
#include <gtest/gtest.h>

#include "tests/e2e/e2e_support.h"
#include "tests/prep/tiny_corpus.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kAddressSpaceMib = 2048;
constexpr long kPeakRssBoundKib = 300 * 1024;

class HostileCorpusCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    WriteTinyCorpus(Good(), {.utterances = 8, .frames = 30, .markers = 3, .fap_map = true, .seed = Seed()});
    const BoundedRun train =
        RunBounded({FACECAP_CLI, "train", Good().string(), "--out", Models().string(), "--quiet"}, kAddressSpaceMib);
    ASSERT_EQ(train.exit_code, 0) << train.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Good() { return dir_->path() / "good.h5"; }
  static fs::path Models() { return dir_->path() / "models"; }

  static fs::path Copy(const std::string& name) {
    const fs::path copy = dir_->path() / name;
    fs::copy_file(Good(), copy, fs::copy_options::overwrite_existing);
    return copy;
  }

  // `facecap train` and `facecap eval` on `corpus` both fail cleanly with `needle` in the message.
  static void ExpectBothRefuse(const fs::path& corpus, const std::string& needle) {
    const std::vector<std::vector<std::string>> commands = {
        {FACECAP_CLI, "train", corpus.string(), "--out", (dir_->path() / "unused").string(), "--quiet"},
        // A report folder of its own: an existing one is refused before the corpus is read.
        {FACECAP_CLI, "eval", "--models", Models().string(), "--corpus", corpus.string(), "--report",
         (dir_->path() / ("report-" + corpus.stem().string())).string()},
    };
    for (const auto& argv : commands) {
      SCOPED_TRACE(argv[1]);
      const BoundedRun run = RunBounded(argv, kAddressSpaceMib);
      EXPECT_EQ(run.signal, 0) << run.output;
      EXPECT_EQ(run.exit_code, 1) << run.output;
      EXPECT_NE(run.output.find("facecap: error: " + corpus.string()), std::string::npos) << run.output;
      EXPECT_NE(run.output.find(needle), std::string::npos) << run.output;
      EXPECT_LT(run.peak_rss_kib, kPeakRssBoundKib) << run.output;
    }
  }

  static TempDir* dir_;
};
TempDir* HostileCorpusCli::dir_ = nullptr;

TEST_F(HostileCorpusCli, TheGoodCorpusEvaluates) {
  const BoundedRun run =
      RunBounded({FACECAP_CLI, "eval", "--models", Models().string(), "--corpus", Good().string(), "--report",
                  (dir_->path() / "report-good").string()},
                 kAddressSpaceMib);
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("report: "), std::string::npos) << run.output;
}

TEST_F(HostileCorpusCli, DamagedHeapObjectNamesFileAndAttribute) {
  const fs::path corpus = Copy("damaged.h5");
  DamageHeapStringSize(corpus, "facecap-corpus", std::uint64_t{1} << 40);
  ExpectBothRefuse(corpus, ": / attribute \"format\": global heap object");
}

TEST_F(HostileCorpusCli, FillValueBombIsRefusedBeforeAllocating) {
  const fs::path corpus = Copy("bomb.h5");
  DeclareRowsWithoutData(corpus, 3'000'000);
  ExpectBothRefuse(corpus, ": /utterances/s100-happy-1/faps: declares 114000000 values but has no data stored");
}

}  // namespace
}  // namespace facecap::test
