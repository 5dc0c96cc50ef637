// `facecap experiment make` and `analyse` end to end (under xvfb-run): a small simulated session (6
// sentences × 4 emotions, 2 held out for testing) is prepped and four quick models trained on it;
// the experiment's stimulus videos must be as long
// as their FAP streams and the neutral utterance, carry its audio (the speech channel of the
// neutral take, sample for sample in EXP/audio), and come with balanced orders and objective
// labels; the overwrite rule and the answers' protection hold; analyse reads answers back.
#include <gtest/gtest.h>

#include "core/fap_sequence.h"
#include "core/io/audio_file.h"
#include "core/io/fap_file.h"
#include "core/io/file_util.h"
#include "core/session.h"
#include "experiment/experiment_design.h"
#include "experiment/listener_session.h"
#include "experiment/trial_order.h"
#include "prep/corpus_reader.h"
#include "prep/pipeline.h"
#include "render/video_probe.h"
#include "sim/simulator.h"
#include "tests/e2e/e2e_support.h"
#include "tests/render/render_test_support.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"
#include "training/model.h"
#include "training/trainer.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

std::pair<int, std::string> Experiment(const std::string& arguments) {
  return RunCommand(Quote(FACECAP_CLI) + " experiment " + arguments + " 2>&1");
}

TEST(ExperimentMake, StimuliWithNeutralAudioOrdersAndAnalysis) {
  if (!HaveDisplay()) GTEST_SKIP() << "no X display (run under xvfb-run)";
  TempDir dir;
  const fs::path session = dir / "session";
  sim::Simulate(SmallSession(session, 6, {core::Emotion::kNeutral, core::Emotion::kHappy, core::Emotion::kAngry,
                                          core::Emotion::kSad}, Seed()));
  prep::PrepOptions prep_options;
  prep_options.export_split.test_sentences_per_emotion = 2;  // the classifier needs spread within a class
  prep::RunPrep(session, prep_options);
  const prep::Corpus corpus = prep::ReadCorpus(session / "corpus.h5", {.markers = false, .emotion = {}});
  train::TrainOptions quick;
  quick.pca.components = 2;
  quick.fit.max_iterations = 3;
  fs::create_directories(dir / "models");
  for (const auto& model : train::TrainModels(corpus, quick)) train::SaveModel(model, dir / "models" / (model.emotion + ".json"));
  const auto neutral_tests = corpus.Select("neutral", "test");
  ASSERT_FALSE(neutral_tests.empty());
  const prep::CorpusUtterance& neutral = *neutral_tests.front();

  const fs::path exp = dir / "exp";
  const std::string make = "make --models " + Quote(dir / "models") + " --sentences " + neutral.sentence_id +
                           " --emotions happy,angry,sad,neutral --listeners 2 --seed 7 --size 96x72 --out " + Quote(exp);
  auto [code, output] = Experiment(make);
  ASSERT_EQ(code, 0) << output;
  EXPECT_NE(output.find("made 4 stimuli"), std::string::npos) << output;

  const experiment::Experiment e = experiment::LoadExperiment(exp);
  ASSERT_EQ(e.stimuli.size(), 4u);
  ASSERT_EQ(e.sentences.size(), 1u);
  EXPECT_EQ(e.sentences[0].timing, "corpus utterance " + neutral.id);

  // The audio is the neutral take's speech channel, sample for sample.
  const core::SessionInfo info = core::SessionInfo::Load(session / "session.json");
  const core::AudioTrack take_audio = io::ReadAudio(session / "takes" / neutral.id / "audio.wav");
  const core::AudioTrack stimulus_audio = io::ReadAudio(exp / e.stimuli[0].audio);
  ASSERT_EQ(stimulus_audio.channel_count(), 1);
  ASSERT_EQ(stimulus_audio.frame_count(), take_audio.frame_count());
  EXPECT_EQ(stimulus_audio.rate_hz, take_audio.rate_hz);
  EXPECT_EQ((stimulus_audio.samples.col(0) - take_audio.samples.col(info.speech_channel)).cwiseAbs().maxCoeff(), 0.0f);

  std::vector<std::string> ids;
  for (const auto& s : e.stimuli) {
    ids.push_back(s.id);
    EXPECT_EQ(s.audio, e.stimuli[0].audio) << s.id;  // every emotion of the sentence shares it
    EXPECT_EQ(s.frames, neutral.frames()) << s.id;   // on the neutral timing
    const core::FapSequence faps = io::ReadFap(exp / s.fap);
    EXPECT_EQ(faps.frame_count(), s.frames) << s.id;
    const render::VideoInfo video = render::ProbeVideo(exp / s.video);
    EXPECT_EQ(video.frames, faps.frame_count()) << s.id;
    EXPECT_NEAR(video.fps, faps.fps, 1e-6) << s.id;
    EXPECT_EQ(video.width, 96);
    EXPECT_EQ(video.height, 72);
    ASSERT_TRUE(video.has_audio) << s.id;
    EXPECT_NEAR(video.audio_duration_s, video.video_duration_s, 1.0 / video.fps) << s.id;
  }
  // The emotions' FAP streams differ (the face is what the listener judges).
  EXPECT_NE(io::ReadFileBytes(exp / e.stimuli[0].fap), io::ReadFileBytes(exp / e.stimuli[1].fap));
  ASSERT_EQ(e.listener_ids, (std::vector<std::string>{"L01", "L02"}));
  for (const auto& listener : e.listener_ids) {
    const auto order = experiment::ReadOrder(experiment::OrderPath(exp, listener), ids);
    EXPECT_EQ(std::set<std::string>(order.begin(), order.end()).size(), 4u) << listener;
  }
  ASSERT_TRUE(e.objective) << e.objective_note;
  EXPECT_EQ(e.objective->predicted.size(), 4u);
  EXPECT_EQ(e.objective->classes, (std::vector<std::string>{"angry", "happy", "neutral", "sad"}));

  // The overwrite rule; and answers are never replaced, even with --force.
  std::tie(code, output) = Experiment(make);
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("--out"), std::string::npos) << output;
  std::tie(code, output) = Experiment("analyse " + Quote(exp));
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("no answers yet"), std::string::npos) << output;
  {
    experiment::ListenerSession listener(exp, "L01");
    while (!listener.finished()) listener.Answer(listener.current().emotion == "sad" ? "neutral" : listener.current().emotion, 0.8, 0);
  }
  std::tie(code, output) = Experiment(make + " --force");
  EXPECT_EQ(code, 1) << output;
  EXPECT_NE(output.find("answers"), std::string::npos) << output;
  std::tie(code, output) = Experiment("analyse " + Quote(exp) + " --json " + Quote(dir / "analysis.json"));
  ASSERT_EQ(code, 0) << output;
  EXPECT_NE(output.find("Objective classifier"), std::string::npos) << output;
  const auto json = nlohmann::json::parse(io::ReadFileBytes(dir / "analysis.json"));
  // Rows and columns: happy, angry, sad, neutral; sad was answered neutral.
  EXPECT_EQ(json["listening"]["confusion"], nlohmann::json::parse("[[1,0,0,0],[0,1,0,0],[0,0,0,1],[0,0,0,1]]"));
  EXPECT_EQ(json["listening"]["overall"]["correct"], 3);
}

TEST(ExperimentMake, BadInputsNameThemselves) {
  TempDir dir;
  fs::create_directories(dir / "models");
  for (const auto& [arguments, expected] : std::vector<std::pair<std::string, std::string>>{
           {"--sentences s001 --emotions happy,happy", "emotions"},
           {"--sentences s001 --answers happy", "answers"},
           {"--sentences s001 --size 97x72", "width"},
           {"--sentences s001 --repetitions 0", "repetitions"},
           {"--sentences s001 --emotions calm", "no model for emotion calm"}}) {
    auto [code, output] = Experiment("make --models " + Quote(dir / "models") + " " + arguments + " --out " + Quote(dir / "exp"));
    EXPECT_EQ(code, 1) << arguments << ": " << output;
    EXPECT_NE(output.find(expected), std::string::npos) << arguments << ": " << output;
  }
}

}  // namespace
}  // namespace facecap::test
