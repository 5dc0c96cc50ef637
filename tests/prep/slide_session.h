#pragma once
// The realistic actor's session that the sliding-reference tests share (head_frame_slide_test,
// head_frame_session_gains_test): 3 sentences × neutral, surprised, angry, whose forehead
// references slide with the brows (sim/skin_slide.h); tracker artefacts off, so that the head
// frame is what is measured (tracker artefacts: marker_artefacts_test).
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "prep/pipeline.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {

// FACECAP_SLIDE_SESSION_SENTENCES (default 3) records more sentences per emotion: ctest keeps
// the session small, the figures in docs/head-frame.md say what a larger pool of takes gives.
inline int SlideSessionSentences() {
  const char* env = std::getenv("FACECAP_SLIDE_SESSION_SENTENCES");
  return env && *env ? std::clamp(std::atoi(env), 1, 75) : 3;
}

inline void SimulateSlideSession(const std::filesystem::path& out, std::uint64_t seed) {
  sim::SimulationOptions options = SmallSession(
      out, SlideSessionSentences(), {core::Emotion::kNeutral, core::Emotion::kSurprised, core::Emotion::kAngry}, seed);
  options.actor_model = sim::ActorModel::kRealistic;
  options.audio_rate_hz = 16000;  // the audio is not what these tests look at
  options.artefacts.enabled = false;
  sim::Simulate(options);
}

// One take of a session as prep loads it (labelled markers).
inline prep::PrepTake LoadSessionTake(const std::filesystem::path& session, const std::string& id) {
  prep::SessionContext where;
  where.session_dir = session;
  return prep::LoadPrepTake(where, id, /*unlabelled=*/false);
}

// The session's take ids, sorted.
inline std::vector<std::string> SortedTakeIds(const std::filesystem::path& session) {
  std::vector<std::string> ids;
  for (const auto& entry : std::filesystem::directory_iterator(session / "takes")) ids.push_back(entry.path().filename().string());
  std::sort(ids.begin(), ids.end());
  return ids;
}

// A test suite over one such session at the run's seed (FACECAP_TEST_SEED), simulated once.
class SlideSessionSuite : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    SimulateSlideSession(dir_->path() / "session", Seed());
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::filesystem::path Session() { return dir_->path() / "session"; }
  static inline TempDir* dir_ = nullptr;
};

}  // namespace facecap::test
