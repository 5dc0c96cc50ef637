// The experiment library without rendering: seeded balanced orders (against brute force), the
// answers CSV (round trip, torn last line, bad rows), Wilson intervals and binomial tails against
// hand-computed values, the confusion matrix, design.json, the listener session's resume and
// AnalyseExperiment on a synthetic answer set.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <set>

#include "core/error.h"
#include "core/io/file_util.h"
#include "experiment/analysis.h"
#include "experiment/answers.h"
#include "experiment/experiment_design.h"
#include "experiment/listener_session.h"
#include "training/recognition_table.h"
#include "experiment/trial_order.h"
#include "tests/experiment/experiment_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using namespace facecap::experiment;
using namespace facecap::train;  // the recognition statistics live in training/ (shared with the classifier)

// Whether the counts can be laid out with no emotion twice in a row, the first not `previous`,
// by trying every next emotion.
bool BruteForceArrangeable(std::vector<int> counts, int previous) {
  bool any = false;
  for (std::size_t e = 0; e < counts.size(); ++e) {
    if (counts[e] == 0) continue;
    any = true;
    if (static_cast<int>(e) == previous) continue;
    --counts[e];
    const bool ok = BruteForceArrangeable(counts, static_cast<int>(e));
    ++counts[e];
    if (ok) return true;
  }
  return !any;
}

int AdjacentRepeats(const std::vector<int>& order, const std::vector<int>& emotion_of) {
  int repeats = 0;
  for (std::size_t i = 1; i < order.size(); ++i)
    repeats += emotion_of[static_cast<std::size_t>(order[i])] == emotion_of[static_cast<std::size_t>(order[i - 1])];
  return repeats;
}

TEST(TrialOrder, GeneratorIsSplitmix64) {
  OrderRng rng(0);  // splitmix64's published first outputs for seed 0
  EXPECT_EQ(rng.Next(), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(rng.Next(), 0x6e789e6aa1b965f4ULL);
  // Bounded draws are uniform: 30 000 draws below 3 land within 3 % of 10 000 each.
  OrderRng bounded(Seed());
  std::vector<int> counts(3, 0);
  for (int i = 0; i < 30000; ++i) ++counts[bounded.Below(3)];
  for (int c : counts) EXPECT_NEAR(c, 10000, 300);
}

TEST(TrialOrder, ArrangeableRuleMatchesBruteForce) {
  for (int a = 0; a <= 4; ++a)
    for (int b = 0; b <= 4; ++b)
      for (int c = 0; c <= 3; ++c)
        for (int previous = -1; previous < 3; ++previous) {
          const std::vector<int> counts = {a, b, c};
          EXPECT_EQ(CanArrangeWithoutRepeats(counts, previous), BruteForceArrangeable(counts, previous))
              << a << " " << b << " " << c << " after " << previous;
        }
}

TEST(TrialOrder, BalancedSeededAndWithoutRepeats) {
  // 3 sentences × 4 emotions, each stimulus twice.
  std::vector<int> emotion_of;
  for (int s = 0; s < 3; ++s)
    for (int e = 0; e < 4; ++e) emotion_of.push_back(e);
  const std::uint64_t seed = Seed();
  const auto order = BalancedOrder(emotion_of, 2, seed);
  ASSERT_EQ(order.size(), 24u);
  std::map<int, int> seen;
  for (int i : order) ++seen[i];
  for (int i = 0; i < 12; ++i) EXPECT_EQ(seen[i], 2) << "stimulus " << i;
  EXPECT_EQ(AdjacentRepeats(order, emotion_of), 0);
  EXPECT_EQ(BalancedOrder(emotion_of, 2, seed), order);
  EXPECT_NE(BalancedOrder(emotion_of, 2, seed + 1), order);
  EXPECT_NE(ListenerSeed(seed, 0), ListenerSeed(seed, 1));

  // Over many seeds every stimulus comes first about equally often (1/12 of 2 400 = 200).
  std::vector<int> first(12, 0);
  for (int k = 0; k < 2400; ++k) ++first[static_cast<std::size_t>(BalancedOrder(emotion_of, 1, ListenerSeed(seed, k)).front())];
  for (int c : first) EXPECT_NEAR(c, 200, 60);

  // One emotion dominating: counts {5, 1} can only be laid out with 3 repeats (x x y x x x at best
  // is x y x x x x … the minimum is 5 − 1 − 1 = 3); the relaxed rule reaches the minimum.
  const std::vector<int> lopsided = {0, 0, 0, 0, 0, 1};
  for (int k = 0; k < 20; ++k) EXPECT_EQ(AdjacentRepeats(BalancedOrder(lopsided, 1, ListenerSeed(seed, k)), lopsided), 3);
  EXPECT_THROW(BalancedOrder({}, 1, seed), Error);
  EXPECT_THROW(BalancedOrder(emotion_of, 0, seed), Error);
}

TEST(TrialOrder, FileRoundTripAndBadFiles) {
  TempDir dir;
  const std::vector<std::string> ids = {"s001-happy", "s001-sad", "s002-happy"};
  WriteOrder(dir / "orders" / "L01.csv", {"s001-sad", "s002-happy", "s001-happy"});
  EXPECT_EQ(ReadOrder(dir / "orders" / "L01.csv", ids), (std::vector<std::string>{"s001-sad", "s002-happy", "s001-happy"}));
  for (const auto& [text, line] : std::vector<std::pair<std::string, std::string>>{
           {"trial,stim\n1,s001-sad\n", ":1"}, {"trial,stimulus\n2,s001-sad\n", ":2"}, {"trial,stimulus\n1,s009-sad\n", ":2"}}) {
    io::WriteFileAtomically(dir / "bad.csv", text);
    try {
      ReadOrder(dir / "bad.csv", ids);
      ADD_FAILURE() << text;
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.csv" + line), std::string::npos) << e.what();
    }
  }
}

Answer MakeAnswer(int trial, const std::string& stimulus, const std::string& chosen, double rt) {
  Answer a;
  a.listener = "L01";
  a.trial = trial;
  a.stimulus = stimulus;
  a.sentence = stimulus.substr(0, 4);
  a.emotion = stimulus.substr(5);
  a.answer = chosen;
  a.response_time_s = rt;
  a.replays = trial % 2;
  a.answered_utc = "2026-01-01T00:00:0" + std::to_string(trial) + "Z";
  return a;
}

TEST(Answers, CsvRoundTripTornTailAndBadRows) {
  TempDir dir;
  const fs::path path = dir / "answers" / "L01.csv";
  const std::vector<Answer> written = {MakeAnswer(1, "s001-happy", "happy", 1.25), MakeAnswer(2, "s002-sad", "neutral", 0.5),
                                       MakeAnswer(3, "s001-angry", "angry", 2.0)};
  {
    AnswerLog log(path);
    for (const auto& a : written) log.Append(a);
    EXPECT_THROW(log.Append(MakeAnswer(7, "s001-happy", "happy", 1)), Error);
  }
  EXPECT_EQ(ReadAnswers(path), written);
  EXPECT_EQ(io::ReadFileBytes(path).substr(0, std::string(kAnswersHeader).size()), kAnswersHeader);
  EXPECT_NE(io::ReadFileBytes(path).find("L01,2,s002-sad,s002,sad,neutral,0.500,0,2026-01-01T00:00:02Z\n"), std::string::npos);

  // A crash in the middle of a row: the torn tail is no answer, and the next open cuts it off.
  { std::ofstream(path, std::ios::app) << "L01,4,s002-hap"; }
  const ParsedAnswers torn = ParseAnswers(io::ReadFileBytes(path), path.string());
  EXPECT_TRUE(torn.torn_tail);
  EXPECT_EQ(torn.answers, written);
  {
    AnswerLog log(path);
    EXPECT_EQ(log.answers(), written);
    log.Append(MakeAnswer(4, "s002-happy", "sad", 0.75));
  }
  const auto four = ReadAnswers(path);
  ASSERT_EQ(four.size(), 4u);
  EXPECT_EQ(four[3], MakeAnswer(4, "s002-happy", "sad", 0.75));

  for (const auto& [row, expected] : std::vector<std::pair<std::string, std::string>>{
           {"L01,5,s001-happy,s001,happy,happy,1.0,0\n", "9 fields"},
           {"L01,7,s001-happy,s001,happy,happy,1.0,0,x\n", "trial 5"},
           {"L01,5,s001-happy,s001,happy,happy,-1,0,x\n", "response time"},
           {"L01,5,s001-happy,s001,happy,happy,1.0,many,x\n", "replay"}}) {
    const std::string bytes = io::ReadFileBytes(path) + row;
    try {
      ParseAnswers(bytes, "answers.csv");
      ADD_FAILURE() << row;
    } catch (const FormatError& e) {
      EXPECT_NE(std::string(e.what()).find("answers.csv:6"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
}

TEST(Statistics, WilsonAndBinomialAgainstHandValues) {
  // Values computed by hand (Python, exact sums): Wilson 95 % with z = 1.959964.
  const ConfidenceInterval seven = WilsonInterval(7, 10);
  EXPECT_NEAR(seven.low, 0.39677814746114537, 1e-12);
  EXPECT_NEAR(seven.high, 0.8922087325936989, 1e-12);
  const ConfidenceInterval none = WilsonInterval(0, 8);
  EXPECT_EQ(none.low, 0.0);
  EXPECT_NEAR(none.high, 0.32440756488388023, 1e-12);
  const ConfidenceInterval all = WilsonInterval(12, 12);
  EXPECT_NEAR(all.low, 0.7575059933447592, 1e-12);
  EXPECT_EQ(all.high, 1.0);
  EXPECT_EQ(WilsonInterval(0, 0).low, 0.0);
  EXPECT_EQ(WilsonInterval(0, 0).high, 1.0);
  EXPECT_THROW(WilsonInterval(5, 4), Error);

  EXPECT_NEAR(BinomialUpperTail(7, 10, 0.25), 0.003505706787109375, 1e-15);
  EXPECT_NEAR(BinomialUpperTail(3, 4, 0.25), 0.05078125, 1e-15);
  EXPECT_NEAR(BinomialUpperTail(2, 4, 0.5), 0.6875, 1e-15);
  EXPECT_EQ(BinomialUpperTail(0, 5, 0.25), 1.0);
  EXPECT_NEAR(BinomialUpperTail(60, 100, 0.25) / 1.3268346743587383e-13, 1.0, 1e-9);  // small tails keep their digits
  EXPECT_THROW(BinomialUpperTail(6, 5, 0.25), Error);
  EXPECT_THROW(BinomialUpperTail(1, 5, 1.5), Error);
}

TEST(Statistics, ConfusionMatrixAndRates) {
  const std::vector<std::string> emotions = {"happy", "sad", "surprised"}, categories = {"happy", "sad", "neutral", "angry"};
  const std::vector<std::string> truth = {"happy", "happy", "happy", "happy", "sad", "sad", "surprised", "surprised"};
  const std::vector<std::string> chosen = {"happy", "happy", "happy", "neutral", "sad", "angry", "happy", "neutral"};
  const RecognitionTable table = MakeRecognitionTable(truth, chosen, emotions, categories);
  EXPECT_EQ(table.counts, (std::vector<std::vector<std::int64_t>>{{3, 0, 1, 0}, {0, 1, 0, 1}, {1, 0, 1, 0}}));
  EXPECT_DOUBLE_EQ(table.chance, 0.25);
  EXPECT_EQ(table.rows[0].correct, 3);
  EXPECT_EQ(table.rows[0].trials, 4);
  EXPECT_DOUBLE_EQ(table.rows[0].rate, 0.75);
  EXPECT_NEAR(table.rows[0].ci95.low, 0.30064184258240184, 1e-12);
  EXPECT_NEAR(table.rows[0].ci95.high, 0.9544127391902995, 1e-12);
  EXPECT_NEAR(table.rows[0].p_chance, 0.05078125, 1e-15);
  EXPECT_FALSE(table.rows[2].answerable);  // "surprised" is no category: never right
  EXPECT_EQ(table.rows[2].correct, 0);
  EXPECT_EQ(table.overall.trials, 8);
  EXPECT_EQ(table.overall.correct, 4);
  EXPECT_EQ(table.Count("surprised", "happy"), 1);
  EXPECT_NE(FormatTable(table, "t").find("(not an answer category)"), std::string::npos);
  EXPECT_THROW(MakeRecognitionTable({"happy"}, {"bored"}, emotions, categories), Error);
  EXPECT_THROW(MakeRecognitionTable({"calm"}, {"happy"}, emotions, categories), Error);
  EXPECT_THROW(MakeRecognitionTable({"happy"}, {}, emotions, categories), Error);
}

TEST(Design, CheckNamesTheFieldAndJsonRoundTrips) {
  ExperimentDesign design;
  design.models_dir = "m";
  design.sentences = {"s001"};
  design.emotions = {"happy", "sad"};
  EXPECT_NO_THROW(design.Check());
  auto refused = [&](auto change, const std::string& field) {
    ExperimentDesign bad = design;
    change(bad);
    try {
      bad.Check();
      ADD_FAILURE() << field;
    } catch (const OptionsError& e) {
      EXPECT_NE(std::string(e.what()).find("experiment." + field), std::string::npos) << e.what();
    }
  };
  refused([](auto& d) { d.emotions = {"happy", "happy"}; }, "emotions");
  refused([](auto& d) { d.answers = {"happy"}; }, "answers");
  refused([](auto& d) { d.answers = {"happy", "very sad"}; }, "answers");
  refused([](auto& d) { d.sentences.clear(); }, "sentences");
  refused([](auto& d) { d.repetitions = 0; }, "repetitions");
  refused([](auto& d) { d.width = 641; }, "width");
  refused([](auto& d) { d.listeners = 0; }, "listeners");

  TempDir dir;
  const Experiment made = WriteSyntheticExperiment(dir.path(), {});
  const Experiment loaded = LoadExperiment(dir.path());
  EXPECT_EQ(ExperimentToJson(loaded), ExperimentToJson(made));
  EXPECT_EQ(loaded.stimuli.size(), 12u);
  EXPECT_EQ(loaded.listener_ids, (std::vector<std::string>{"L01", "L02"}));
  std::string text = io::ReadFileBytes(DesignPath(dir.path()));
  text.replace(text.find("\"emotion\": \"sad\""), 16, "\"emotion\": \"bored\"");
  try {
    ExperimentFromJson(text, "design.json");
    ADD_FAILURE();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("stimuli"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("emotion"), std::string::npos) << e.what();
  }
}

TEST(ListenerSession, ResumesAtTheFirstUnansweredTrial) {
  TempDir dir;
  WriteSyntheticExperiment(dir.path(), {});
  std::vector<std::string> shown;
  {
    ListenerSession session(dir.path(), "L02");
    EXPECT_EQ(session.trial_count(), 12);
    for (int i = 0; i < 5; ++i) {
      shown.push_back(session.current().id);
      session.Answer("happy", 0.5 + i, 0);
    }
    EXPECT_THROW(session.Answer("bored", 1, 0), Error);
  }
  ListenerSession again(dir.path(), "L02");  // as after a crash: nothing answered is lost
  EXPECT_EQ(again.answered(), 5);
  const auto order = ReadOrder(OrderPath(dir.path(), "L02"), [&] {
    std::vector<std::string> ids;
    for (const auto& s : again.experiment().stimuli) ids.push_back(s.id);
    return ids;
  }());
  EXPECT_EQ(again.current().id, order[5]);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(shown[static_cast<std::size_t>(i)], order[static_cast<std::size_t>(i)]);
  try {
    ListenerSession unknown(dir.path(), "L09");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("L01, L02"), std::string::npos) << e.what();
  }
}

TEST(Analysis, SyntheticAnswerSet) {
  TempDir dir;
  const Experiment e = WriteSyntheticExperiment(dir.path(), {.sentences = 3, .listeners = 2, .seed = Seed()});
  // Listener L01 is always right; L02 answers "neutral" to everything but sad stimuli, which it
  // takes for angry. Expected counts per shown emotion (3 stimuli each per listener):
  std::map<std::string, std::map<std::string, int>> expected;
  for (const std::string listener : {"L01", "L02"}) {
    ListenerSession session(dir.path(), listener);
    while (!session.finished()) {
      const std::string emotion = session.current().emotion;
      const std::string answer = listener == std::string("L01") ? emotion : emotion == "sad" ? "angry" : "neutral";
      ++expected[emotion][answer];
      session.Answer(answer, 1.0, 0);
    }
  }
  const ExperimentAnalysis analysis = AnalyseExperiment(dir.path());
  ASSERT_EQ(analysis.listeners.size(), 2u);
  EXPECT_EQ(analysis.listeners[1].answered, 12);
  const auto& t = analysis.listening;
  for (const auto& emotion : t.emotions)
    for (const auto& category : t.categories) EXPECT_EQ(t.Count(emotion, category), expected[emotion][category]) << emotion << "→" << category;
  // happy: 3 of 6 right (L01); neutral: 6 of 6; sad: 3 of 6.
  EXPECT_EQ(t.rows[0].correct, 3);
  EXPECT_EQ(t.rows[0].trials, 6);
  EXPECT_EQ(t.rows[3].correct, 6);
  EXPECT_EQ(t.overall.correct, 15);
  EXPECT_EQ(t.overall.trials, 24);
  EXPECT_NEAR(t.overall.p_chance, BinomialUpperTail(15, 24, 0.25), 1e-15);
  EXPECT_NEAR(t.rows[3].ci95.low, WilsonInterval(6, 6).low, 1e-15);
  // Objective labels: the first sentence's stimuli shifted to the next emotion, the others right.
  ASSERT_TRUE(analysis.objective);
  EXPECT_EQ(analysis.objective->Count("happy", "angry"), 1);
  EXPECT_EQ(analysis.objective->Count("happy", "happy"), 2);
  EXPECT_EQ(analysis.objective->overall.correct, 8);
  const auto json = AnalysisToJson(analysis);
  EXPECT_EQ(json["listening"]["confusion"][3][3], 6);
  EXPECT_EQ(json["objective"]["overall"]["correct"], 8);

  // An answer file that does not match the order is refused naming the file and the trial.
  std::string bytes = io::ReadFileBytes(AnswersPath(dir.path(), "L01"));
  const std::size_t row = bytes.find("\nL01,2,") + 1;
  const std::size_t stimulus_at = bytes.find(',', bytes.find(',', row) + 1) + 1;
  bytes.replace(stimulus_at, 4, "s009");
  io::WriteFileAtomically(AnswersPath(dir.path(), "L01"), bytes);
  try {
    AnalyseExperiment(dir.path());
    ADD_FAILURE();
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("L01.csv"), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("trial 2"), std::string::npos) << error.what();
  }
}

TEST(Analysis, NoAnswersYet) {
  TempDir dir;
  WriteSyntheticExperiment(dir.path(), {});
  EXPECT_THROW(AnalyseExperiment(dir.path()), Error);
  EXPECT_THROW(AnalyseExperiment(dir / "missing"), IoError);
}

}  // namespace
}  // namespace facecap::test
