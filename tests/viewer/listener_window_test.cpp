// The listener window (facecap-listen) under xvfb: a scripted listener answers a seeded stimulus
// list by clicking the window's buttons; the answers CSV and the confusion matrix must be the
// expected ones, the decoded stimulus must be on screen, replays are counted, and a session
// closed half-way (as by a crash) resumes at the first unanswered trial with nothing lost.
#include <gtest/gtest.h>

#include <map>

#include <QPushButton>
#include <QTest>

#include "core/audio_track.h"
#include "core/error.h"
#include "core/io/audio_file.h"
#include "experiment/analysis.h"
#include "experiment/answers.h"
#include "experiment/trial_order.h"
#include "render/video_writer.h"
#include "tests/experiment/experiment_test_support.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/listener_window.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

// Grey level of stimulus `index`'s pictures, so the test can tell which one is on screen.
int LevelOf(std::size_t index) { return 30 + 15 * static_cast<int>(index); }

// Tiny decodable stimuli: grey frames of the stimulus's level, a tone for each sentence.
void WriteStimulusFiles(const fs::path& exp, const experiment::Experiment& e) {
  fs::create_directories(exp / "stimuli");
  fs::create_directories(exp / "audio");
  for (std::size_t i = 0; i < e.stimuli.size(); ++i) {
    const auto& s = e.stimuli[i];
    render::VideoOptions options;
    options.width = 64;
    options.height = 48;
    options.fps = s.fps;
    render::VideoWriter writer(exp / s.video, options);
    render::RgbImage frame(64, 48);
    std::fill(frame.pixels.begin(), frame.pixels.end(), static_cast<std::uint8_t>(LevelOf(i)));
    for (std::int64_t f = 0; f < s.frames; ++f) writer.Write(frame);
    writer.Finish();
    if (!fs::exists(exp / s.audio)) {
      core::AudioTrack tone(1, 16000 * s.frames / 25, 16000.0);
      for (std::int64_t k = 0; k < tone.frame_count(); ++k) tone.samples(k, 0) = 0.2f * std::sin(0.1f * static_cast<float>(k));
      io::WriteAudio(tone, exp / s.audio);
    }
  }
}

QPushButton* Button(viewer::ListenerWindow& window, const std::string& name) {
  auto* button = window.findChild<QPushButton*>(QString::fromStdString(name));
  EXPECT_NE(button, nullptr) << name;
  return button;
}

// Answers trials until `stop_after` answers were given in this window or the session ends. The
// answer of each trial is drawn from `rng`; trial 2 is replayed once before its answer.
void AnswerTrials(viewer::ListenerWindow& window, std::mt19937_64& rng, int stop_after,
                  std::vector<std::pair<std::string, std::string>>& given) {
  const auto& categories = window.session().categories();
  for (int n = 0; n < stop_after && !window.session().finished(); ++n) {
    ASSERT_TRUE(WaitUntil([&] { return window.answering(); })) << "trial " << window.trial() << " never offered a choice";
    const int trial = window.trial();
    const experiment::Stimulus& stimulus = window.session().current();
    // The decoded stimulus is what is on screen.
    const std::size_t index = static_cast<std::size_t>(&stimulus - window.session().experiment().stimuli.data());
    const QColor centre = window.frame().pixelColor(32, 24);
    EXPECT_NEAR(centre.red(), LevelOf(index), 4) << stimulus.id;
    if (trial == 2) {
      QTest::mouseClick(Button(window, "replay"), Qt::LeftButton);
      EXPECT_EQ(window.playings(), 2);
      ASSERT_TRUE(WaitUntil([&] { return Button(window, "replay")->isEnabled(); }));
    }
    const std::string answer = categories[std::uniform_int_distribution<std::size_t>(0, categories.size() - 1)(rng)];
    given.emplace_back(stimulus.id, answer);
    QTest::mouseClick(Button(window, "answer_" + answer), Qt::LeftButton);
    EXPECT_EQ(window.session().answered(), trial);  // on disk before the next stimulus
  }
}

TEST(ListenerWindow, ScriptedListenerGivesTheExpectedCsvAndConfusion) {
  TempDir dir;
  const fs::path exp = dir / "exp";
  SyntheticExperimentOptions options;
  options.sentences = 2;
  options.seed = Seed();
  const experiment::Experiment e = WriteSyntheticExperiment(exp, options);
  WriteStimulusFiles(exp, e);
  std::vector<std::string> ids;
  for (const auto& s : e.stimuli) ids.push_back(s.id);
  const std::vector<std::string> order = experiment::ReadOrder(experiment::OrderPath(exp, "L01"), ids);

  auto rng = Rng(11);
  std::vector<std::pair<std::string, std::string>> given;
  {
    viewer::ListenerWindow window(exp, "L01");
    window.show();
    AnswerTrials(window, rng, 3, given);
  }  // closed half-way, as a crash would leave it
  {
    viewer::ListenerWindow window(exp, "L01");
    EXPECT_EQ(window.trial(), 4);  // resumes at the first unanswered trial
    window.show();
    AnswerTrials(window, rng, 100, given);
    EXPECT_TRUE(WaitUntil([&] { return window.trial() == 0; }));
    for (const auto& category : window.session().categories()) EXPECT_FALSE(Button(window, "answer_" + category)->isEnabled());
  }

  // The CSV: one row per trial in the order's sequence, with the scripted answers.
  const auto answers = experiment::ReadAnswers(experiment::AnswersPath(exp, "L01"));
  ASSERT_EQ(answers.size(), order.size());
  ASSERT_EQ(given.size(), order.size());
  std::map<std::string, std::map<std::string, std::int64_t>> expected;
  for (std::size_t i = 0; i < answers.size(); ++i) {
    const auto& a = answers[i];
    const experiment::Stimulus* stimulus = e.FindStimulus(order[i]);
    EXPECT_EQ(a.listener, "L01");
    EXPECT_EQ(a.trial, static_cast<int>(i) + 1);
    EXPECT_EQ(a.stimulus, order[i]);
    EXPECT_EQ(given[i].first, order[i]);
    EXPECT_EQ(a.sentence, stimulus->sentence);
    EXPECT_EQ(a.emotion, stimulus->emotion);
    EXPECT_EQ(a.answer, given[i].second);
    EXPECT_EQ(a.replays, a.trial == 2 ? 1 : 0) << "trial " << a.trial;
    EXPECT_GE(a.response_time_s, 0.0);
    EXPECT_FALSE(a.answered_utc.empty());
    ++expected[stimulus->emotion][given[i].second];
  }
  const experiment::ExperimentAnalysis analysis = experiment::AnalyseExperiment(exp);
  for (const auto& emotion : analysis.listening.emotions)
    for (const auto& category : analysis.listening.categories)
      EXPECT_EQ(analysis.listening.Count(emotion, category), expected[emotion][category]) << emotion << " → " << category;
  EXPECT_EQ(analysis.listening.overall.trials, static_cast<std::int64_t>(order.size()));
}

TEST(ListenerWindow, NoReplayWhenTheDesignSaysSo) {
  TempDir dir;
  const fs::path exp = dir / "exp";
  SyntheticExperimentOptions options;
  options.sentences = 1;
  options.replay_allowed = false;
  const experiment::Experiment e = WriteSyntheticExperiment(exp, options);
  WriteStimulusFiles(exp, e);
  viewer::ListenerWindow window(exp, "L02");
  window.show();
  ASSERT_TRUE(WaitUntil([&] { return window.answering(); }));
  EXPECT_FALSE(Button(window, "replay")->isVisible());
  EXPECT_FALSE(Button(window, "replay")->isEnabled());
  EXPECT_THROW(viewer::ListenerWindow(exp, "L07"), Error);
}

}  // namespace
}  // namespace facecap::test
