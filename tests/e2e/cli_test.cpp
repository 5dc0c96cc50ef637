// The `facecap` binary as a user runs it: demo, info, dump, convert, formats, synth, eval, train,
// --help, --version, and the way it reports bad input (exit status 1 and one clear line on stderr).
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/audio_track.h"
#include "core/io/audio_file.h"
#include "core/take_info.h"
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
  static std::filesystem::path Demo(const std::string& name) { return demo_dir_->path() / "demo" / "formats" / name; }
  static std::filesystem::path Take(const std::string& name) {
    return demo_dir_->path() / "demo" / "session" / "takes" / "s001-happy-1" / name;
  }
  static std::filesystem::path Truth(const std::string& name) {
    return demo_dir_->path() / "demo" / "session" / "truth" / "s001-happy-1" / name;
  }
  static TempDir* demo_dir_;
  static CliRun* demo_;
  TempDir dir_;
};
TempDir* Cli::demo_dir_ = nullptr;
CliRun* Cli::demo_ = nullptr;

TEST_F(Cli, DemoSimulatesASessionAndWritesEveryFormat) {
  ASSERT_EQ(demo_->status, 0) << demo_->out << demo_->err;
  for (const char* name : {"take.c3d", "take_int16.c3d", "take.trc", "take.tsv", "take_a.tsv", "labels.TextGrid",
                           "labels_short.TextGrid", "labels_chrono.TextGrid", "labels.json", "phones.lab",
                           "labels.par", "audio.wav", "audio.flac", "faps.fap"})
    EXPECT_TRUE(std::filesystem::exists(Demo(name))) << name;
  for (const char* name : {"session.json", "layout.json", "audio/session.wav", "labels/session.TextGrid",
                           "takes/s003-angry-1/markers_unlabelled.c3d"})
    EXPECT_TRUE(std::filesystem::exists(demo_dir_->path() / "demo" / "session" / name)) << name;
  EXPECT_NE(demo_->out.find("140 takes"), std::string::npos) << demo_->out;
  // Streamed through the emulated QTM tracker and recorded: every happy take identical to the served one.
  std::size_t identical = 0;
  for (auto at = demo_->out.find("bit-identical"); at != std::string::npos; at = demo_->out.find("bit-identical", at + 1))
    ++identical;
  EXPECT_EQ(identical, 3u) << demo_->out;
  EXPECT_EQ(demo_->out.find("DIFFERENT"), std::string::npos) << demo_->out;
  // The takes were recorded with their audio through PulseAudio, and prep found each take in its own
  // recording by the sync pulses.
  for (const char* take : {"s001-happy-1", "s002-happy-1", "s003-happy-1"}) {
    const auto dir = demo_dir_->path() / "demo" / "recorded" / "takes" / take;
    EXPECT_TRUE(std::filesystem::exists(dir / "markers.c3d")) << take;
    EXPECT_TRUE(std::filesystem::exists(dir / "recording.wav")) << take;
    const auto json = nlohmann::json::parse(ReadText(dir / "take.json"));
    EXPECT_EQ(json["audio_file"], "takes/" + std::string(take) + "/recording.wav");
    bool synced = false;
    for (const auto& entry : json["history"])
      synced |= entry["stage"] == "sync" && entry.value("step", "") == "fit" && entry["offset_s"].get<double>() > 0;
    EXPECT_TRUE(synced) << json.dump(2);
  }
  EXPECT_NE(demo_->out.find("found in its recording at"), std::string::npos) << demo_->out;
  EXPECT_TRUE(std::filesystem::exists(demo_dir_->path() / "demo" / "recorded" / "catalog.sqlite"));
  // …and prepared into a corpus.
  EXPECT_NE(demo_->out.find("3 of 3 takes prepared"), std::string::npos) << demo_->out;
  EXPECT_TRUE(std::filesystem::exists(demo_dir_->path() / "demo" / "recorded" / "corpus.h5"));
  EXPECT_NE(demo_->out.find("all 13 files written and read back"), std::string::npos) << demo_->out;
  EXPECT_EQ(demo_->out.find("MISMATCH"), std::string::npos) << demo_->out;
  // …and trained, synthesised and evaluated.
  const auto demo = demo_dir_->path() / "demo";
  for (const char* emotion : {"neutral", "happy", "sad", "angry", "surprised", "disgusted", "afraid"}) {
    EXPECT_TRUE(std::filesystem::exists(demo / "models" / (std::string(emotion) + ".json"))) << emotion;
    for (const char* ext : {".fap", ".c3d", ".wav", ".TextGrid"})
      EXPECT_TRUE(std::filesystem::exists(demo / "synth" / (std::string(emotion) + ext))) << emotion << ext;
  }
  EXPECT_TRUE(std::filesystem::exists(demo / "models" / "report" / "report.html"));
  EXPECT_NE(demo_->out.find("140 of 140 takes prepared"), std::string::npos) << demo_->out;
  EXPECT_NE(demo_->out.find("emotion recognisability"), std::string::npos) << demo_->out;
  EXPECT_EQ(demo_->out.find("NOT FINITE"), std::string::npos) << demo_->out;
  // …and ends with the talking head: a video per emotion and the contact sheet, or (no display,
  // no renderer) the reason it was skipped.
  EXPECT_NE(demo_->out.find("the talking head"), std::string::npos) << demo_->out;
  if (demo_->out.find("   skipped: ") == std::string::npos) {
    for (const char* emotion : {"neutral", "happy", "sad", "angry", "surprised", "disgusted", "afraid"})
      EXPECT_GT(std::filesystem::file_size(demo / "synth" / (std::string(emotion) + ".mp4")), 10000u) << emotion;
    EXPECT_TRUE(std::filesystem::exists(demo / "synth" / "contact_sheet.png"));
  }
}

TEST_F(Cli, SynthAndEvalUseTheDemoModels) {
  ASSERT_EQ(demo_->status, 0) << demo_->err;
  const auto demo = demo_dir_->path() / "demo";
  const CliRun text = Facecap("synth --model " + Quote(demo / "models" / "sad.json") +
                                  " --text 'Vi ses i morgon.' --out " + Quote(dir_ / "sad.fap") + " --csv " +
                                  Quote(dir_ / "sad.csv") + " --markers " + Quote(dir_ / "sad.trc") + " --audio " +
                                  Quote(dir_ / "sad.wav") + " --labels-out " + Quote(dir_ / "sad.TextGrid"),
                              dir_);
  ASSERT_EQ(text.status, 0) << text.err;
  const auto fap = nlohmann::json::parse(Facecap("info --json " + Quote(dir_ / "sad.fap"), dir_).out);
  const auto trc = nlohmann::json::parse(Facecap("info --json " + Quote(dir_ / "sad.trc"), dir_).out);
  const auto wav = nlohmann::json::parse(Facecap("info --json " + Quote(dir_ / "sad.wav"), dir_).out);
  EXPECT_EQ(fap["frames"], trc["frames"]);
  EXPECT_EQ(fap["faps_sent"].size(), 38u);
  EXPECT_NEAR(wav["seconds"].get<double>(), fap["frames"].get<double>() / 60.0, 0.05);
  // The same sequence from the written labels gives the same frames.
  const CliRun labels = Facecap("synth --model " + Quote(demo / "models" / "sad.json") + " --labels " +
                                    Quote(dir_ / "sad.TextGrid") + " --out " + Quote(dir_ / "again.fap"),
                                dir_);
  ASSERT_EQ(labels.status, 0) << labels.err;
  // Same frame count and values; only the stream name in the header differs.
  const auto body = [](const std::string& file) { return file.substr(file.find('\n', file.find("2.1 ")) + 1); };
  EXPECT_EQ(nlohmann::json::parse(Facecap("info --json " + Quote(dir_ / "again.fap"), dir_).out)["frames"], fap["frames"]);
  EXPECT_TRUE(body(ReadText(dir_ / "again.fap")) == body(ReadText(dir_ / "sad.fap")));
  // Emotion blending: weight 0 is the first model's synthesis exactly; 0.5 is named after both and
  // differs from it.
  const auto blend = [&](const char* weight, const char* out) {
    return Facecap("synth --model " + Quote(demo / "models" / "sad.json") + " --blend-model " +
                       Quote(demo / "models" / "happy.json") + " --blend " + weight + " --labels " +
                       Quote(dir_ / "sad.TextGrid") + " --out " + Quote(dir_ / out), dir_);
  };
  const CliRun blend0 = blend("0", "blend0.fap");
  ASSERT_EQ(blend0.status, 0) << blend0.err;
  EXPECT_TRUE(body(ReadText(dir_ / "blend0.fap")) == body(ReadText(dir_ / "again.fap")));
  const CliRun half = blend("0.5", "blend.fap");
  ASSERT_EQ(half.status, 0) << half.err;
  EXPECT_NE(half.out.find("with sad+happy"), std::string::npos) << half.out;
  EXPECT_FALSE(body(ReadText(dir_ / "blend.fap")) == body(ReadText(dir_ / "again.fap")));
  EXPECT_NE(blend("1.5", "x.fap").status, 0);

  const CliRun eval = Facecap("eval --json --no-recognition --models " + Quote(demo / "models") + " --corpus " +
                                  Quote(demo / "session" / "corpus.h5") + " --allow-unseen --report " + Quote(dir_ / "report"),
                              dir_);
  ASSERT_EQ(eval.status, 0) << eval.err;
  const auto json = nlohmann::json::parse(eval.out);
  ASSERT_EQ(json["emotions"].size(), 7u);
  // The demo's actor is the realistic one: there the model does not beat the per-class baselines
  // (docs/model.md, "What the held-out error is made of"), but it beats the neutral model: by
  // 10 % or more over the emotions, in at least five of the six, and in none is it worse by more
  // than 10 %. Sad, the emotion nearest neutral, is the one that can lose on the demo's 4 test
  // sentences (session 31: 37.95 against 36.19, −4.9 %; with 10 test sentences, 30 per emotion,
  // it gains 23 %). The utterance-centred RMSE is the plain one less the offsets.
  double gain_sum = 0;
  int emotions_with_neutral_model = 0, beaten = 0;
  for (const auto& e : json["emotions"]) {
    const auto& methods = e["methods"];
    EXPECT_EQ(methods[0]["method"], "cohen-massaro");
    for (const auto& m : methods) {
      EXPECT_GT(m["dynamic_rmse_fapu"].get<double>(), 0.0) << e["emotion"] << m["method"];
      EXPECT_LE(m["dynamic_rmse_fapu"].get<double>(), m["rmse_fapu"].get<double>() + 1e-9) << e["emotion"] << m["method"];
      if (m["method"] == "neutral-model") {
        const double model = methods[0]["rmse_fapu"].get<double>(), neutral = m["rmse_fapu"].get<double>();
        EXPECT_LE(model, 1.10 * neutral) << e["emotion"];
        beaten += model < neutral;
        gain_sum += 1.0 - model / neutral;
        ++emotions_with_neutral_model;
      }
    }
  }
  ASSERT_EQ(emotions_with_neutral_model, 6);
  EXPECT_GE(beaten, 5);
  EXPECT_GE(gain_sum / emotions_with_neutral_model, 0.10);
  EXPECT_TRUE(std::filesystem::exists(dir_ / "report" / "report.html"));

  const CliRun joy = Facecap("train " + Quote(demo / "session" / "corpus.h5") + " --emotions joy --out " +
                                 Quote(dir_ / "m"), dir_);
  EXPECT_EQ(joy.status, 1);
  EXPECT_NE(joy.err.find("no utterances of emotion \"joy\""), std::string::npos) << joy.err;
  WriteText(dir_ / "bad.json", R"({"format": "facecap-model", "version": 7})");
  const CliRun bad = Facecap("synth --model " + Quote(dir_ / "bad.json") + " --text Hej --out " + Quote(dir_ / "x.fap"), dir_);
  EXPECT_EQ(bad.status, 1);
  EXPECT_NE(bad.err.find("bad.json"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("version"), std::string::npos) << bad.err;
}

TEST_F(Cli, InfoJsonHasTheDocumentedKeys) {
  const auto take = nlohmann::json::parse(ReadText(Take("take.json")));
  const CliRun run = Facecap("info --json " + Quote(Demo("take.c3d")), dir_);
  ASSERT_EQ(run.status, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json["format"], "c3d");
  EXPECT_EQ(json["frames"], take["frames"]);
  EXPECT_EQ(json["markers"], 29);
  EXPECT_EQ(json["rate_hz"], 60.0);
  EXPECT_EQ(json["first_frame"], 1);
  EXPECT_EQ(json["labels"][0], "LeftEar");
  EXPECT_EQ(json["analog_channels"], 1);
  EXPECT_EQ(json["analog_rate_hz"], 600.0);
  ASSERT_EQ(json["events"].size(), 2u);
  EXPECT_EQ(json["events"][0]["name"], "SpeechStart");
  EXPECT_NEAR(json["events"][0]["time_s"].get<double>(), 0.5, 0.02);

  const CliRun labels = Facecap("info --json " + Quote(Demo("labels_short.TextGrid")), dir_);
  ASSERT_EQ(labels.status, 0) << labels.err;
  const auto truth = nlohmann::json::parse(Facecap("info --json " + Quote(Truth("phones.TextGrid")), dir_).out);
  const auto tiers = nlohmann::json::parse(labels.out)["tiers"];
  ASSERT_EQ(tiers.size(), 2u);
  EXPECT_EQ(tiers[0]["name"], "words");
  EXPECT_EQ(tiers[1]["name"], "phones");
  EXPECT_EQ(tiers[1]["kind"], "interval");
  EXPECT_EQ(tiers[1]["count"], truth["tiers"][1]["count"]);
  EXPECT_GT(tiers[1]["count"].get<int>(), 20);

  const CliRun audio = Facecap("info --json " + Quote(Demo("audio.flac")), dir_);
  ASSERT_EQ(audio.status, 0) << audio.err;
  const auto audio_json = nlohmann::json::parse(audio.out);
  EXPECT_EQ(audio_json["channels"], 2);
  EXPECT_EQ(audio_json["rate_hz"], 48000.0);
  EXPECT_NEAR(audio_json["seconds"].get<double>(), take["frames"].get<double>() / 60.0, 1e-3);
}

TEST_F(Cli, DumpPrintsOneFrameWithNullsForMissingMarkers) {
  // A simulated take with an occlusion gap, and the frame where it starts.
  std::filesystem::path take_dir;
  nlohmann::json gap;
  for (const auto& entry : std::filesystem::directory_iterator(demo_dir_->path() / "demo" / "session" / "takes")) {
    const auto take = nlohmann::json::parse(ReadText(entry.path() / "take.json"));
    if (!take["gaps"].empty()) {
      take_dir = entry.path();
      gap = take["gaps"][0];
      break;
    }
  }
  ASSERT_FALSE(take_dir.empty()) << "the demo session should have occlusion gaps";
  const int frame = gap["first_frame"].get<int>();
  const CliRun run = Facecap("dump --json --frame " + std::to_string(frame) + " " + Quote(take_dir / "markers.c3d"), dir_);
  ASSERT_EQ(run.status, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_EQ(json["frame_index"], frame);
  EXPECT_EQ(json["frame_number"], frame + 1);
  bool saw_gap = false;
  for (const auto& marker : json["markers"])
    if (marker["name"] == gap["marker"]) {
      EXPECT_TRUE(marker["x"].is_null());
      EXPECT_TRUE(marker["residual"].is_null());
      saw_gap = true;
    }
  EXPECT_TRUE(saw_gap);

  const auto take = nlohmann::json::parse(ReadText(Take("take.json")));
  const CliRun demo_frame = Facecap("dump --json --frame 3 " + Quote(Demo("take.c3d")), dir_);
  ASSERT_EQ(demo_frame.status, 0) << demo_frame.err;
  const auto demo_json = nlohmann::json::parse(demo_frame.out);
  EXPECT_FALSE(demo_json["markers"][0]["x"].is_null());  // the left ear is never occluded
  EXPECT_GT(demo_json["markers"][0]["residual"].get<double>(), 0.0);
  ASSERT_EQ(demo_json["analog"].size(), 1u);
  EXPECT_EQ(demo_json["analog"][0]["samples"].size(), 10u);  // 600 Hz analog at 60 Hz: 10 samples per frame

  const int frames = take["frames"].get<int>();
  const CliRun outside = Facecap("dump --frame " + std::to_string(frames) + " " + Quote(Demo("take.c3d")), dir_);
  EXPECT_EQ(outside.status, 1);
  EXPECT_NE(outside.err.find("0.." + std::to_string(frames - 1)), std::string::npos) << outside.err;
}

TEST_F(Cli, ConvertChainsKeepTheData) {
  const auto trc = dir_ / "t.trc", c3d = dir_ / "t.c3d", tsv = dir_ / "t.tsv";
  ASSERT_EQ(Facecap("convert " + Quote(Demo("take.c3d")) + " " + Quote(trc), dir_).status, 0);
  ASSERT_EQ(Facecap("convert " + Quote(trc) + " " + Quote(c3d), dir_).status, 0);
  ASSERT_EQ(Facecap("convert " + Quote(c3d) + " " + Quote(tsv), dir_).status, 0);
  const auto a = nlohmann::json::parse(Facecap("dump --json --frame 3 " + Quote(Demo("take.c3d")), dir_).out);
  const auto b = nlohmann::json::parse(Facecap("dump --json --frame 3 " + Quote(tsv), dir_).out);
  ASSERT_EQ(a["markers"].size(), 29u);
  for (int m = 0; m < 29; ++m)
    for (const char* axis : {"x", "y", "z"}) {
      ASSERT_EQ(a["markers"][m][axis].is_null(), b["markers"][m][axis].is_null()) << m;
      if (!a["markers"][m][axis].is_null()) {
        EXPECT_EQ(a["markers"][m][axis].get<double>(), b["markers"][m][axis].get<double>()) << m << axis;
      }
    }

  const auto grid = dir_ / "l.TextGrid", lab = dir_ / "l.lab";
  ASSERT_EQ(Facecap("convert --textgrid-style chronological " + Quote(Demo("labels.json")) + " " + Quote(grid), dir_).status, 0);
  std::string grid_bytes = ReadText(grid);
  std::erase(grid_bytes, '\0');  // ASCII labels give UTF-8; others UTF-16 BE, as Praat writes them
  EXPECT_NE(grid_bytes.find("Praat chronological TextGrid text file"), std::string::npos);
  ASSERT_EQ(Facecap("convert " + Quote(grid) + " " + Quote(lab), dir_).status, 0);
  const auto lab_info = nlohmann::json::parse(Facecap("info --json " + Quote(lab), dir_).out);
  const auto json_info = nlohmann::json::parse(Facecap("info --json " + Quote(Demo("labels.json")), dir_).out);
  EXPECT_EQ(lab_info["format"], "htk");
  EXPECT_EQ(lab_info["tiers"][0]["count"], json_info["tiers"][1]["count"]);  // the phones tier

  const CliRun wrong = Facecap("convert " + Quote(Demo("take.c3d")) + " " + Quote(dir_ / "x.TextGrid"), dir_);
  EXPECT_EQ(wrong.status, 1);
  EXPECT_NE(wrong.err.find(".trc"), std::string::npos) << wrong.err;
}

TEST_F(Cli, SimulateChecksOptionsBeforeWork) {
  const CliRun ok = Facecap("simulate --quiet --sentences 1 --emotions surprised --seed 4 --out " + Quote(dir_ / "s"), dir_);
  ASSERT_EQ(ok.status, 0) << ok.err;
  EXPECT_NE(ok.out.find("simulated 1 takes"), std::string::npos) << ok.out;
  EXPECT_TRUE(std::filesystem::exists(dir_ / "s" / "takes" / "s001-surprised-1" / "markers.c3d"));
  const CliRun emotion = Facecap("simulate --emotions happy,joyful --out " + Quote(dir_ / "t"), dir_);
  EXPECT_EQ(emotion.status, 1);
  EXPECT_NE(emotion.err.find("\"joyful\""), std::string::npos) << emotion.err;
  const CliRun noise = Facecap("simulate --noise-mm -1 --out " + Quote(dir_ / "t"), dir_);
  EXPECT_EQ(noise.status, 1);
  EXPECT_NE(noise.err.find("noise_mm = -1 must be >= 0"), std::string::npos) << noise.err;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "t"));
}

TEST_F(Cli, PrepTakesPreparesOnlyThoseAndMovesOnlyThemInTheCatalog) {
  const CliRun sim = Facecap("simulate --quiet --sentences 3 --emotions neutral --seed 6 --out " + Quote(dir_ / "s"), dir_);
  ASSERT_EQ(sim.status, 0) << sim.err;
  const CliRun prep = Facecap("prep " + Quote(dir_ / "s") + " --quiet --test-sentences 1 --takes s002-neutral-1", dir_);
  ASSERT_EQ(prep.status, 0) << prep.out << prep.err;
  EXPECT_NE(prep.out.find("1 of 1 takes prepared"), std::string::npos) << prep.out;
  EXPECT_NE(prep.out.find("export skipped"), std::string::npos) << prep.out;
  EXPECT_FALSE(std::filesystem::exists(dir_ / "s" / "corpus.h5"));
  const CliRun takes = Facecap("takes --json " + Quote(dir_ / "s"), dir_);
  ASSERT_EQ(takes.status, 0) << takes.err;
  const auto rows = nlohmann::json::parse(takes.out);
  ASSERT_EQ(rows.size(), 3u);
  for (const auto& row : rows)
    EXPECT_EQ(row["status"], row["id"] == "s002-neutral-1" ? "labelled" : "recorded") << row["id"];
  const CliRun unknown = Facecap("prep " + Quote(dir_ / "s") + " --quiet --takes s002-neutral-1,s007-neutral-1", dir_);
  EXPECT_EQ(unknown.status, 1);
  EXPECT_EQ(unknown.err.rfind("facecap: error: prep: session ", 0), 0u) << unknown.err;
  EXPECT_NE(unknown.err.find("has no take s007-neutral-1"), std::string::npos) << unknown.err;
}

// facecap audio import (the DAT case): a markers-only copy of a simulated session (no audio_file,
// no audio/) gets its takes' audio from the session recording — a dry run first, which writes
// nothing — and then prep syncs them; a file without sync is named on stderr, exit status 1.
TEST(CliAudio, ImportIntoAMarkersOnlySessionThenPrep) {
  namespace fs = std::filesystem;
  TempDir dir;
  const CliRun sim = Facecap("simulate --quiet --sentences 2 --emotions neutral,happy --seed 8 --out " + Quote(dir / "s"), dir);
  ASSERT_EQ(sim.status, 0) << sim.err;
  const fs::path copy = dir / "c";
  fs::create_directories(copy);
  for (const char* name : {"takes", "labels"}) fs::copy(dir / "s" / name, copy / name, fs::copy_options::recursive);
  for (const char* name : {"session.json", "layout.json", "prompts.tsv"}) fs::copy_file(dir / "s" / name, copy / name);
  for (const auto& entry : fs::directory_iterator(copy / "takes")) {
    core::TakeInfo info = core::TakeInfo::Load(entry.path() / "take.json");
    info.audio_file.reset();
    info.Save(entry.path() / "take.json");
  }
  const fs::path take_json = copy / "takes" / "s001-happy-1" / "take.json";
  const std::string before = ReadText(take_json);
  const std::string import = "audio import " + Quote(copy) + " " + Quote(dir / "s" / "audio" / "session.wav") + " --quiet";

  const CliRun dry = Facecap(import + " --dry-run", dir);
  ASSERT_EQ(dry.status, 0) << dry.out << dry.err;
  EXPECT_NE(dry.out.find("dry run: would import 4 of 4 takes"), std::string::npos) << dry.out;
  EXPECT_EQ(ReadText(take_json), before);
  EXPECT_FALSE(fs::exists(copy / "audio"));

  const CliRun run = Facecap(import, dir);
  ASSERT_EQ(run.status, 0) << run.out << run.err;
  EXPECT_NE(run.out.find("imported 4 of 4 takes"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("s001-happy-1           imported   audio/session.wav"), std::string::npos) << run.out;
  EXPECT_EQ(core::TakeInfo::Load(take_json).audio_file.value_or(""), "audio/session.wav");
  EXPECT_TRUE(fs::exists(copy / "audio" / "session.wav"));
  const CliRun prep = Facecap("prep " + Quote(copy) + " --quiet --test-sentences 1", dir);
  ASSERT_EQ(prep.status, 0) << prep.out << prep.err;
  EXPECT_NE(prep.out.find("4 of 4 takes prepared"), std::string::npos) << prep.out;

  core::AudioTrack silence(2, 96000, 48000);
  silence.samples.setZero();
  io::WriteAudio(silence, dir / "nosync.wav");
  const CliRun bad = Facecap("audio import " + Quote(copy) + " " + Quote(dir / "nosync.wav") + " --quiet", dir);
  EXPECT_EQ(bad.status, 1) << bad.out;
  EXPECT_EQ(bad.err.rfind("facecap: error: audio import: no pulse train, start/stop pulses or LTC found", 0), 0u) << bad.err;
  EXPECT_NE(bad.err.find("nosync.wav"), std::string::npos) << bad.err;
  const CliRun help = Facecap("audio import --help", dir);
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("--dry-run"), std::string::npos) << help.out;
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

// A C3D that ends early is read up to its last complete frame and `info` says so (issue 20).
TEST_F(Cli, InfoMarksATruncatedC3d) {
  const std::string bytes = ReadText(Demo("take.c3d"));
  const auto full = nlohmann::json::parse(Facecap("info --json " + Quote(Demo("take.c3d")), dir_).out);
  EXPECT_FALSE(full["truncated"].get<bool>());
  WriteText(dir_ / "short.c3d", bytes.substr(0, bytes.size() / 2));
  const CliRun run = Facecap("info --json " + Quote(dir_ / "short.c3d"), dir_);
  ASSERT_EQ(run.status, 0) << run.err;
  const auto json = nlohmann::json::parse(run.out);
  EXPECT_TRUE(json["truncated"].get<bool>());
  EXPECT_LT(json["frames"].get<int>(), full["frames"].get<int>());
  EXPECT_GT(json["frames"].get<int>(), 0);
  ASSERT_EQ(json["warnings"].size(), 1u);
  EXPECT_NE(json["warnings"][0].get<std::string>().find("complete frames"), std::string::npos) << json["warnings"][0];
  const CliRun text = Facecap("info " + Quote(dir_ / "short.c3d"), dir_);
  EXPECT_NE(text.out.find("truncated:"), std::string::npos) << text.out;
}

TEST_F(Cli, HelpOnEverySubcommandAndVersion) {
  for (const char* command : {"info", "dump", "convert", "formats", "demo", "simulate", "train", "synth", "eval"}) {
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
  // dump: 2000 Hz analog at 200 Hz gives 10 samples of each of the 69 channels per frame.
  const CliRun dump = Facecap("dump --json --frame 0 " + Quote(qualisys), dir_);
  ASSERT_EQ(dump.status, 0) << dump.err;
  const auto frame = nlohmann::json::parse(dump.out);
  EXPECT_EQ(frame["frame_number"], 705);
  ASSERT_EQ(frame["analog"].size(), 69u);
  EXPECT_EQ(frame["analog"][0]["samples"].size(), 10u);
  EXPECT_EQ(frame["markers"].size(), 55u);
}

// The Montreal Forced Aligner round trip as a user runs it (docs/aligner.md): export the corpus,
// let "MFA" write OUT/<speaker>/<take-id>.TextGrid (here the session's own take-time truth, which
// is what a perfect aligner would give for the exported wav), copy the manifest, prep --labels OUT.
// A plain TEST, so it runs without the suite's demo.
TEST(CliAligner, ExportForTheAlignerAndPrepItsOutput) {
  namespace fs = std::filesystem;
  TempDir dir;
  const fs::path session = dir / "s", corpus = dir / "corpus", out = dir / "mfa_out";
  ASSERT_EQ(Facecap("simulate --out " + Quote(session) + " --sentences 1 --emotions neutral,happy --seed 5 --quiet", dir).status, 0);
  // The truth's phones are espeak mnemonics; with MFA's swedish_mfa the default (ipa) is right.
  const CliRun exported =
      Facecap("export " + Quote(session) + " --format aligner --phone-set espeak-sv --out " + Quote(corpus) + " --quiet", dir);
  ASSERT_EQ(exported.status, 0) << exported.err;
  EXPECT_NE(exported.out.find("2 takes"), std::string::npos) << exported.out;
  EXPECT_NE(exported.out.find("next: mfa align " + corpus.string() + " DICTIONARY(espeak-sv) ACOUSTIC_MODEL OUT"),
            std::string::npos)
      << exported.out;
  const auto manifest = nlohmann::json::parse(ReadText(corpus / "facecap_aligner.json"));
  EXPECT_EQ(manifest["speaker"], "simulated_actor_seed_5");
  EXPECT_EQ(manifest["phone_set"], "espeak-sv");
  ASSERT_EQ(manifest["takes"].size(), 2u);
  const std::string speaker = manifest["speaker"];
  fs::create_directories(out / speaker);
  for (const auto& take : manifest["takes"]) {
    const std::string id = take["id"];
    const auto wav = nlohmann::json::parse(Facecap("info --json " + Quote(corpus / take["wav"].get<std::string>()), dir).out);
    EXPECT_EQ(wav["channels"], 1) << id;
    EXPECT_EQ(wav["rate_hz"], 48000.0) << id;
    EXPECT_EQ(wav["frames"], take["samples"]) << id;
    EXPECT_EQ(ReadText(corpus / take["lab"].get<std::string>()), take["text"].get<std::string>() + "\n") << id;
    fs::copy_file(session / "truth" / id / "phones.TextGrid", out / speaker / (id + ".TextGrid"));
  }

  // Without the manifest beside them the files' time base is unknown: every take fails, saying so.
  const CliRun guessed = Facecap("prep " + Quote(session) + " --labels " + Quote(out) + " --quiet --stages sync,labels", dir);
  EXPECT_EQ(guessed.status, 1);
  EXPECT_NE(guessed.out.find("holds no facecap_aligner.json"), std::string::npos) << guessed.out;

  fs::copy_file(corpus / "facecap_aligner.json", out / "facecap_aligner.json");
  const CliRun prepared = Facecap("prep " + Quote(session) + " --labels " + Quote(out) + " --quiet --report " +
                                      Quote(dir / "report.json") + " --test-sentences 0",
                                  dir);
  ASSERT_EQ(prepared.status, 0) << prepared.out << prepared.err;
  EXPECT_NE(prepared.out.find("2 of 2 takes prepared"), std::string::npos) << prepared.out;
  for (const auto& take : nlohmann::json::parse(ReadText(dir / "report.json"))["takes"]) {
    const std::string id = take["id"];
    EXPECT_EQ(fs::path(take["stages"]["labels"]["source"].get<std::string>()), out / speaker / (id + ".TextGrid"));
    const auto history = nlohmann::json::parse(ReadText(session / "takes" / id / "take.json"))["history"];
    bool labelled = false;
    for (const auto& entry : history)
      if (entry["stage"] == "labels") labelled = entry["time_base"] == "take" && entry["phone_set"] == "espeak-sv";
    EXPECT_TRUE(labelled) << id;
  }

  // Refusals: a folder with a user's file, no --out, an option that does not apply.
  fs::create_directories(dir / "busy");
  WriteText(dir / "busy" / "notes.txt", "mine");
  const CliRun busy = Facecap("export " + Quote(session) + " --format aligner --out " + Quote(dir / "busy") + " --quiet", dir);
  EXPECT_EQ(busy.status, 1);
  EXPECT_NE(busy.err.find("is not empty"), std::string::npos) << busy.err;
  EXPECT_EQ(ReadText(dir / "busy" / "notes.txt"), "mine");
  const CliRun no_out = Facecap("export " + Quote(session) + " --format aligner --quiet", dir);
  EXPECT_EQ(no_out.status, 1);
  EXPECT_NE(no_out.err.find("needs --out"), std::string::npos) << no_out.err;
  const CliRun labels = Facecap("export " + Quote(session) + " --format aligner --out " + Quote(dir / "x") + " --labels " + Quote(out), dir);
  EXPECT_EQ(labels.status, 1);
  EXPECT_NE(labels.err.find("--labels does not apply"), std::string::npos) << labels.err;
}

}  // namespace
}  // namespace facecap::test
