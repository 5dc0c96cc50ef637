// The `facecap` binary as a user runs it: demo, info, dump, convert, formats, --help, --version,
// and the way it reports bad input (exit status 1 and one clear line on stderr).
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace facecap::test {
namespace {

struct CliRun {
  int status = -1;
  std::string out;
  std::string err;
};

// Runs `facecap ARGS` through the shell with stderr captured to a file.
CliRun Facecap(const std::string& args, const TempDir& dir) {
  const std::string err_path = (dir / "stderr.txt").string();
  const std::string command = std::string("'") + FACECAP_CLI + "' " + args + " 2>'" + err_path + "'";
  CliRun run;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return run;
  std::array<char, 4096> buffer{};
  std::size_t got = 0;
  while ((got = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) run.out.append(buffer.data(), got);
  const int raw = pclose(pipe);
  run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  run.err = ReadText(err_path);
  return run;
}

std::string Quote(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

class Cli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    demo_dir_ = new TempDir();
    demo_ = new CliRun(Facecap("demo --out " + Quote(demo_dir_->path() / "demo"), *demo_dir_));
  }
  static void TearDownTestSuite() {
    delete demo_;
    delete demo_dir_;
  }
  static std::filesystem::path Demo(const std::string& name) { return demo_dir_->path() / "demo" / name; }
  static TempDir* demo_dir_;
  static CliRun* demo_;
  TempDir dir_;
};
TempDir* Cli::demo_dir_ = nullptr;
CliRun* Cli::demo_ = nullptr;

TEST_F(Cli, DemoWritesEveryFormatAndReadsItBack) {
  ASSERT_EQ(demo_->status, 0) << demo_->out << demo_->err;
  for (const char* name : {"take.c3d", "take_int16.c3d", "take.trc", "take.tsv", "take_a.tsv", "labels.TextGrid",
                           "labels_short.TextGrid", "labels_chrono.TextGrid", "labels.json", "phones.lab",
                           "labels.par", "audio.wav", "audio.flac", "faps.fap"})
    EXPECT_TRUE(std::filesystem::exists(Demo(name))) << name;
  EXPECT_NE(demo_->out.find("all 13 files written and read back"), std::string::npos) << demo_->out;
  EXPECT_EQ(demo_->out.find("MISMATCH"), std::string::npos) << demo_->out;
}

TEST_F(Cli, InfoJsonHasTheDocumentedKeys) {
  const CliRun run = Facecap("info --json " + Quote(Demo("take.c3d")), dir_);
  ASSERT_EQ(run.status, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json["format"], "c3d");
  EXPECT_EQ(json["frames"], 180);
  EXPECT_EQ(json["markers"], 12);
  EXPECT_EQ(json["rate_hz"], 60.0);
  EXPECT_EQ(json["first_frame"], 1);
  EXPECT_EQ(json["labels"][0], "LeftEar");
  EXPECT_EQ(json["analog_channels"], 2);
  EXPECT_EQ(json["analog_rate_hz"], 600.0);
  ASSERT_EQ(json["events"].size(), 2u);
  EXPECT_EQ(json["events"][0]["name"], "SentenceStart");
  EXPECT_NEAR(json["events"][0]["time_s"].get<double>(), 0.4, 1e-6);

  const CliRun labels = Facecap("info --json " + Quote(Demo("labels_short.TextGrid")), dir_);
  ASSERT_EQ(labels.status, 0) << labels.err;
  const auto tiers = nlohmann::json::parse(labels.out)["tiers"];
  ASSERT_EQ(tiers.size(), 3u);
  EXPECT_EQ(tiers[1]["name"], "phones");
  EXPECT_EQ(tiers[1]["kind"], "interval");
  EXPECT_EQ(tiers[1]["count"], 7);
  EXPECT_EQ(tiers[2]["kind"], "point");
  EXPECT_EQ(tiers[2]["count"], 2);

  const CliRun audio = Facecap("info --json " + Quote(Demo("audio.flac")), dir_);
  ASSERT_EQ(audio.status, 0) << audio.err;
  const auto audio_json = nlohmann::json::parse(audio.out);
  EXPECT_EQ(audio_json["channels"], 2);
  EXPECT_EQ(audio_json["rate_hz"], 16000.0);
  EXPECT_DOUBLE_EQ(audio_json["seconds"].get<double>(), 3.0);
}

TEST_F(Cli, DumpPrintsOneFrameWithNullsForMissingMarkers) {
  const CliRun run = Facecap("dump --json --frame 75 " + Quote(Demo("take.c3d")), dir_);
  ASSERT_EQ(run.status, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json["frame_index"], 75);
  EXPECT_EQ(json["frame_number"], 76);
  const auto& lower_lip = json["markers"][5];
  EXPECT_EQ(lower_lip["name"], "LowerLip");
  EXPECT_TRUE(lower_lip["x"].is_null());  // the demo's occlusion gap covers frames 70..81
  EXPECT_FALSE(json["markers"][0]["x"].is_null());
  EXPECT_GT(json["markers"][0]["residual"].get<double>(), 0.0);
  ASSERT_EQ(json["analog"].size(), 2u);
  const auto& sync = json["analog"][0]["samples"];
  ASSERT_EQ(sync.size(), 10u);  // 600 Hz analog at 60 Hz: 10 samples per frame
  EXPECT_FLOAT_EQ(sync[0].get<float>(), 5.0f);
  EXPECT_FLOAT_EQ(sync[5].get<float>(), 0.0f);

  const CliRun outside = Facecap("dump --frame 180 " + Quote(Demo("take.c3d")), dir_);
  EXPECT_EQ(outside.status, 1);
  EXPECT_NE(outside.err.find("0..179"), std::string::npos) << outside.err;
}

TEST_F(Cli, ConvertChainsKeepTheData) {
  const auto trc = dir_ / "t.trc", c3d = dir_ / "t.c3d", tsv = dir_ / "t.tsv";
  ASSERT_EQ(Facecap("convert " + Quote(Demo("take.c3d")) + " " + Quote(trc), dir_).status, 0);
  ASSERT_EQ(Facecap("convert " + Quote(trc) + " " + Quote(c3d), dir_).status, 0);
  ASSERT_EQ(Facecap("convert " + Quote(c3d) + " " + Quote(tsv), dir_).status, 0);
  const auto a = nlohmann::json::parse(Facecap("dump --json --frame 3 " + Quote(Demo("take.c3d")), dir_).out);
  const auto b = nlohmann::json::parse(Facecap("dump --json --frame 3 " + Quote(tsv), dir_).out);
  for (int m = 0; m < 12; ++m)
    for (const char* axis : {"x", "y", "z"})
      EXPECT_NEAR(a["markers"][m][axis].get<double>(), b["markers"][m][axis].get<double>(), 1e-3) << m << axis;

  const auto grid = dir_ / "l.TextGrid", lab = dir_ / "l.lab";
  ASSERT_EQ(Facecap("convert --textgrid-style chronological " + Quote(Demo("labels.json")) + " " + Quote(grid), dir_).status, 0);
  // "då" is not ASCII, so the grid is UTF-16 BE with a BOM, as Praat writes such files.
  std::string grid_bytes = ReadText(grid);
  EXPECT_EQ(grid_bytes.substr(0, 2), "\xFE\xFF");
  std::erase(grid_bytes, '\0');
  EXPECT_NE(grid_bytes.find("Praat chronological TextGrid text file"), std::string::npos);
  ASSERT_EQ(Facecap("convert " + Quote(grid) + " " + Quote(lab), dir_).status, 0);
  const auto lab_info = nlohmann::json::parse(Facecap("info --json " + Quote(lab), dir_).out);
  EXPECT_EQ(lab_info["format"], "htk");
  EXPECT_EQ(lab_info["tiers"][0]["count"], 7);

  const CliRun wrong = Facecap("convert " + Quote(Demo("take.c3d")) + " " + Quote(dir_ / "x.TextGrid"), dir_);
  EXPECT_EQ(wrong.status, 1);
  EXPECT_NE(wrong.err.find(".trc"), std::string::npos) << wrong.err;
}

TEST_F(Cli, BadInputGivesOneClearErrorLine) {
  std::string bytes = ReadText(Demo("take.c3d"));
  WriteText(dir_ / "cut.c3d", bytes.substr(0, 1000));
  const CliRun cut = Facecap("info " + Quote(dir_ / "cut.c3d"), dir_);
  EXPECT_EQ(cut.status, 1);
  EXPECT_EQ(cut.err.rfind("facecap: error: ", 0), 0u) << cut.err;
  EXPECT_NE(cut.err.find("cut.c3d"), std::string::npos) << cut.err;
  EXPECT_NE(cut.err.find("byte"), std::string::npos) << cut.err;
  WriteText(dir_ / "empty.trc", "");
  const CliRun empty = Facecap("info " + Quote(dir_ / "empty.trc"), dir_);
  EXPECT_EQ(empty.status, 1);
  EXPECT_NE(empty.err.find("empty.trc"), std::string::npos) << empty.err;
  const CliRun absent = Facecap("info " + Quote(dir_ / "absent.c3d"), dir_);
  EXPECT_NE(absent.status, 0);
  EXPECT_NE(absent.err.find("absent.c3d"), std::string::npos) << absent.err;
}

TEST_F(Cli, HelpOnEverySubcommandAndVersion) {
  for (const char* command : {"info", "dump", "convert", "formats", "demo"}) {
    const CliRun help = Facecap(std::string(command) + " --help", dir_);
    EXPECT_EQ(help.status, 0) << command;
    EXPECT_NE(help.out.find("Usage"), std::string::npos) << command << help.out;
  }
  const CliRun version = Facecap("--version", dir_);
  EXPECT_EQ(version.status, 0);
  EXPECT_EQ(version.out.rfind("facecap 0.", 0), 0u) << version.out;
  const CliRun formats = Facecap("formats", dir_);
  for (const char* id : {"c3d", "qtm-tsv", "trc", "textgrid", "htk", "label-json", "bas-partitur", "audio", "fap"})
    EXPECT_NE(formats.out.find(id), std::string::npos) << id;
}

TEST_F(Cli, InfoOnQualisysC3dMatchesTheVendorFacts) {
  FACECAP_REAL_FILE(qualisys, "c3d/qtm/Qualisys.c3d");
  const CliRun run = Facecap("info --json " + Quote(qualisys), dir_);
  ASSERT_EQ(run.status, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json["markers"], 55);
  EXPECT_EQ(json["frames"], 340);
  EXPECT_EQ(json["first_frame"], 705);
  EXPECT_EQ(json["rate_hz"], 200.0);
  EXPECT_EQ(json["analog_channels"], 69);
  EXPECT_EQ(json["analog_rate_hz"], 2000.0);
  EXPECT_FALSE(json["events"].empty());
}

}  // namespace
}  // namespace facecap::test
