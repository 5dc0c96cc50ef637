// `facecap prep --config FILE` and `facecap train --config FILE` through the real binary: the
// values used (file, then flags over it) are written into each take's prep history entry and into
// the prep and train reports; a bad config file is refused naming the file, the key and what was
// expected, before anything is written.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/io/file_util.h"
#include "core/take_info.h"
#include "tests/e2e/e2e_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(io::ReadFileBytes(path)); }

class OptionsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    session_ = dir_.path() / "session";
    const BoundedRun sim = RunFacecap({"simulate", "--out", session_.string(), "--sentences", "3", "--emotions", "happy",
                                    "--seed", "11", "--quiet"});
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
  }
  void Write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

  TempDir dir_;
  fs::path session_;
};

TEST_F(OptionsCli, PrepConfigValuesReachTheTakeHistoryAndTheReport) {
  const fs::path config = dir_.path() / "prep.json";
  Write(config, R"({"gap_fill": {"max_gap_s": 0.4, "method": "pchip"},
                    "head_frame.bone_tolerance_mm": 4.5,
                    "filter": {"cutoff_hz": 10, "order": 3},
                    "labels": {"use_truth_transcription": true, "min_coverage": 0.4},
                    "export": {"test_sentences_per_emotion": 1}})");
  const fs::path report = dir_.path() / "report.json";
  // --cutoff on the command line overrides the file's filter.cutoff_hz. SESSION comes after a
  // list flag (--stages): a list takes one comma-separated argument, not the positional after it.
  const BoundedRun prep = RunFacecap({"prep", "--quiet", "--config", config.string(), "--cutoff", "9", "--report",
                                   report.string(), "--stages", "head,gaps,filter,sync,labels,faps,export",
                                   session_.string()});
  ASSERT_EQ(prep.exit_code, 0) << prep.output;

  const nlohmann::json used = ReadJson(report)["options"];
  EXPECT_EQ(used["gap_fill"]["max_gap_s"], 0.4);
  EXPECT_EQ(used["gap_fill"]["method"], "pchip");
  EXPECT_EQ(used["head_frame"]["bone_tolerance_mm"], 4.5);
  EXPECT_EQ(used["filter"]["cutoff_hz"], 9.0);
  EXPECT_EQ(used["filter"]["order"], 3);
  EXPECT_EQ(used["labels"]["use_truth_transcription"], true);
  EXPECT_EQ(used["labels"]["min_coverage"], 0.4);
  EXPECT_EQ(used["export"]["test_sentences_per_emotion"], 1);
  EXPECT_EQ(used["sync"]["max_jitter_ms"], 1.0);  // not in the file: the default
  EXPECT_EQ(used["stages"], nlohmann::json({"head", "gaps", "filter", "sync", "labels", "faps", "export"}));

  int takes = 0;
  for (const auto& entry : fs::directory_iterator(session_ / "takes")) {
    const nlohmann::json take = ReadJson(entry.path() / "take.json");
    ASSERT_TRUE(take.contains("history")) << entry.path();
    const nlohmann::json& last = take["history"].back();
    EXPECT_EQ(last["stage"], "prep");
    EXPECT_EQ(last["ok"], true) << last.dump();
    EXPECT_EQ(last["options"], used) << entry.path();
    ++takes;
  }
  EXPECT_EQ(takes, 3);
}

TEST_F(OptionsCli, ABadConfigIsRefusedNamingFileKeyAndExpectedBeforeAnythingIsWritten) {
  const fs::path config = dir_.path() / "prep.json";
  Write(config, R"({"sync": {"max_jitter_ms": -1}})");
  const std::string before = io::ReadFileBytes(session_ / "takes" / "s001-happy-1" / "take.json");
  const BoundedRun prep = RunFacecap({"prep", session_.string(), "--quiet", "--config", config.string()});
  EXPECT_EQ(prep.exit_code, 1) << prep.output;
  EXPECT_NE(prep.output.find(config.string() + ": key sync.max_jitter_ms: expected a number > 0, got -1"),
            std::string::npos)
      << prep.output;
  EXPECT_EQ(io::ReadFileBytes(session_ / "takes" / "s001-happy-1" / "take.json"), before);
  EXPECT_FALSE(fs::exists(session_ / "corpus.h5"));

  Write(config, R"({"gap_fill": {"max_gap": 2}})");
  const BoundedRun unknown = RunFacecap({"prep", session_.string(), "--quiet", "--config", config.string()});
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_NE(unknown.output.find("unknown key \"gap_fill.max_gap\" (did you mean \"gap_fill.max_gap_s\"?)"),
            std::string::npos)
      << unknown.output;
}

TEST_F(OptionsCli, TrainConfigValuesReachTheTrainReport) {
  const BoundedRun prep = RunFacecap({"prep", session_.string(), "--quiet", "--truth-labels", "--test-sentences", "1"});
  ASSERT_EQ(prep.exit_code, 0) << prep.output;
  const fs::path config = dir_.path() / "train.json";
  Write(config, R"({"pca": {"components": 3}, "fit.max_iterations": 4, "fit": {"patience": 2}, "seed": 5})");
  const fs::path report = dir_.path() / "train_report.json";
  const BoundedRun train = RunFacecap({"train", (session_ / "corpus.h5").string(), "--out", (dir_.path() / "models").string(),
                                    "--quiet", "--config", config.string(), "--patience", "3", "--report",
                                    report.string()});
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const nlohmann::json json = ReadJson(report);
  EXPECT_EQ(json["options"]["pca"]["components"], 3);
  EXPECT_EQ(json["options"]["fit"]["max_iterations"], 4);
  EXPECT_EQ(json["options"]["fit"]["patience"], 3);  // the flag over the file
  EXPECT_EQ(json["options"]["seed"], 5);
  EXPECT_EQ(json["options"]["frame_stride"], 2);  // the default
  ASSERT_EQ(json["models"].size(), 1u);
  EXPECT_EQ(json["models"][0]["emotion"], "happy");
  EXPECT_EQ(json["models"][0]["components"], 3);
  EXPECT_TRUE(fs::exists(dir_.path() / "models" / "happy.json"));
}

}  // namespace
}  // namespace facecap::test
