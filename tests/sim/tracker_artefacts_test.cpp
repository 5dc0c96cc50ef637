// The realistic session's tracker artefacts (sim/tracker_artefacts.h) against its own truth: what
// truth/<take>/artefacts.csv says happened is in markers.c3d, swaps happen only where two lip
// markers are close and closing fast, the far cheek is lost only beyond the yaw threshold, the
// simple actor's sessions have none, and the options' rules name their field.
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/registry.h"
#include "sim/head_motion.h"
#include "sim/tracker_artefacts.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;

struct Row {
  std::string kind;
  std::int64_t first = 0, frames = 0;
  std::vector<std::string> markers;
  double magnitude = 0, rotation = 0;
};

std::vector<Row> ReadRows(const fs::path& file) {
  std::vector<Row> rows;
  std::istringstream in(ReadText(file));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream fields(line);
    for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
    EXPECT_EQ(f.size(), 6u) << line;
    if (f.size() != 6) continue;
    Row row{f[0], std::stoll(f[1]), std::stoll(f[2]), {}, std::stod(f[4]), std::stod(f[5])};
    std::stringstream names(f[3]);
    for (std::string n; std::getline(names, n, '+');) row.markers.push_back(n);
    rows.push_back(row);
  }
  return rows;
}

Eigen::Matrix3d Rotation(const Csv& pose, Eigen::Index f) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = pose.values(f, 1 + 3 * i + j);
  return r;
}

class TrackerArtefacts : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    sim::SimulationOptions options = SmallSession(Session(), 3, {Emotion::kNeutral, Emotion::kHappy, Emotion::kAngry}, Seed());
    options.actor_model = sim::ActorModel::kRealistic;
    options.audio_rate_hz = 16000;
    options.artefacts.spike_rate_hz = 2.0;  // raised so every take has some
    options.artefacts.jump_rate_hz = 0.5;
    sim::Simulate(options);
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Session() { return dir_->path() / "realistic"; }
  static TempDir* dir_;
};
TempDir* TrackerArtefacts::dir_ = nullptr;

TEST_F(TrackerArtefacts, WhatTheTruthSaysIsInTheRecordedMarkers) {
  const sim::TrackerArtefactOptions defaults;
  const core::MarkerLayout layout = core::MarkerLayout::Load(Session() / "layout.json");
  const sim::ArtefactMarkers chosen = sim::ArtefactMarkers::FromLayout(layout);
  std::map<std::string, int> counts;
  for (const auto& entry : fs::directory_iterator(Session() / "takes")) {
    const std::string id = entry.path().filename().string();
    SCOPED_TRACE(id);
    const fs::path truth = Session() / "truth" / id;
    const core::Take take = io::ReadTake(entry.path() / "markers.c3d");
    const Csv pose = ReadCsv(truth / "head_pose.csv"), head = ReadCsv(truth / "markers_head.csv");
    EXPECT_TRUE(ReadJson(truth / "tracker.json").contains("artefacts"));
    auto true_lab = [&](int m, std::int64_t f) -> Eigen::Vector3d {
      return Rotation(pose, f) * head.values.block<1, 3>(f, 1 + 3 * m).transpose() + pose.values.block<1, 3>(f, 10).transpose();
    };
    auto true_head = [&](int m, std::int64_t f) -> Eigen::Vector3d { return head.values.block<1, 3>(f, 1 + 3 * m).transpose(); };
    const std::vector<Row> rows = ReadRows(truth / "artefacts.csv");
    std::set<std::int64_t> jumped;  // a spike's offset from the truth is its own only outside jumps
    for (const Row& row : rows)
      if (row.kind == "jump")
        for (std::int64_t f = row.first; f < row.first + row.frames; ++f) jumped.insert(f - take.first_frame);
    for (const Row& row : rows) {
      ++counts[row.kind];
      const std::int64_t first = row.first - take.first_frame;  // 0-based row
      ASSERT_GE(first, 0);
      ASSERT_LE(first + row.frames, take.frame_count());
      if (row.kind == "swap") {
        ASSERT_EQ(row.markers.size(), 2u);
        const int a = layout.Find(row.markers[0]), b = layout.Find(row.markers[1]);
        EXPECT_NE(std::find(chosen.lips.begin(), chosen.lips.end(), a), chosen.lips.end()) << row.markers[0];
        EXPECT_NE(std::find(chosen.lips.begin(), chosen.lips.end(), b), chosen.lips.end()) << row.markers[1];
        // Decided from the true positions: close, and closing fast, at the first swapped frame.
        const double d = (true_head(a, first) - true_head(b, first)).norm();
        EXPECT_LT(d, defaults.swap_distance_mm);
        EXPECT_NEAR(d, row.magnitude, 0.01);
        ASSERT_GT(first, 0);
        const double closing = -((true_head(a, first + 1) - true_head(b, first + 1)).norm() -
                                 (true_head(a, first - 1) - true_head(b, first - 1)).norm()) / 2 * take.rate_hz;
        EXPECT_GT(closing, defaults.swap_closing_mm_s);
        EXPECT_GE(row.frames, defaults.swap_min_frames);
        EXPECT_LE(row.frames, defaults.swap_max_frames);
        for (std::int64_t f = first; f < first + row.frames; ++f) {
          if (!take.IsPresent(f, a)) continue;
          const Eigen::Vector3d p = take.Position(f, a).cast<double>();
          EXPECT_LT((p - true_lab(b, f)).norm(), (p - true_lab(a, f)).norm()) << "frame " << f;
        }
      } else if (row.kind == "spike") {
        ASSERT_EQ(row.markers.size(), 1u);
        const int m = layout.Find(row.markers[0]);
        EXPECT_NE(std::find(chosen.lips.begin(), chosen.lips.end(), m), chosen.lips.end());
        EXPECT_GE(row.magnitude, defaults.spike_min_mm);
        EXPECT_LE(row.magnitude, defaults.spike_max_mm);
        EXPECT_LE(row.frames, defaults.spike_max_frames);
        for (std::int64_t f = first; f < first + row.frames; ++f)
          if (take.IsPresent(f, m) && !jumped.count(f)) {
            EXPECT_NEAR((take.Position(f, m).cast<double>() - true_lab(m, f)).norm(), row.magnitude, 1.5);
          }
      } else if (row.kind == "far cheek") {
        const std::vector<int>& side = layout.markers[static_cast<std::size_t>(layout.Find(row.markers[0]))].neutral_mm->x() > 0
                                           ? chosen.left_cheek : chosen.right_cheek;
        EXPECT_EQ(row.markers.size(), side.size());
        for (std::int64_t f = first; f < first + row.frames; ++f) {
          const Eigen::Matrix3d sway = sim::LabFromHeadUpright().transpose() * Rotation(pose, f);
          const double yaw_deg = std::atan2(sway(0, 2), sway(2, 2)) * 180 / M_PI;
          // Turning to its left (positive yaw) hides the face's right side.
          const double away = side == chosen.left_cheek ? -yaw_deg : yaw_deg;
          EXPECT_GT(away, defaults.cheek_return_yaw_deg - 0.01) << "frame " << f;
          if (f == first) {
            EXPECT_GT(away, defaults.cheek_loss_yaw_deg - 0.01);
          }
          for (int m : side) EXPECT_FALSE(take.IsPresent(f, m)) << layout.markers[static_cast<std::size_t>(m)].name << " frame " << f;
        }
      } else if (row.kind == "jump") {
        EXPECT_EQ(row.markers, std::vector<std::string>{"all"});
        EXPECT_GE(row.magnitude, defaults.jump_min_mm);
        EXPECT_LE(row.magnitude, defaults.jump_max_mm);
        EXPECT_LE(row.frames, defaults.jump_max_frames);
        // Every marker, references included, moved by about the jump (its rotation adds < 1 mm here).
        for (std::int64_t f = first; f < first + row.frames; ++f)
          for (int m = 0; m < layout.size(); ++m)
            if (take.IsPresent(f, m) && std::find(chosen.lips.begin(), chosen.lips.end(), m) == chosen.lips.end()) {
              EXPECT_NEAR((take.Position(f, m).cast<double>() - true_lab(m, f)).norm(), row.magnitude, 1.5)
                  << layout.markers[static_cast<std::size_t>(m)].name << " frame " << f;
            }
      } else {
        ADD_FAILURE() << "unknown kind " << row.kind;
      }
    }
  }
  std::printf("artefacts in 9 takes: %d swaps, %d spikes, %d far-cheek losses, %d jumps\n", counts["swap"],
              counts["spike"], counts["far cheek"], counts["jump"]);
  EXPECT_GT(counts["swap"], 3);
  EXPECT_GT(counts["spike"], 10);
  EXPECT_GT(counts["far cheek"], 2);
  EXPECT_GT(counts["jump"], 2);
}

TEST(TrackerArtefactsSimple, TheSimpleActorsSessionHasNone) {
  TempDir dir;
  sim::SimulationOptions options = SmallSession(dir.path() / "simple", 1, {Emotion::kHappy}, Seed());
  options.audio_rate_hz = 16000;
  sim::Simulate(options);
  const fs::path truth = dir.path() / "simple" / "truth" / "s001-happy-1";
  EXPECT_FALSE(fs::exists(truth / "artefacts.csv"));
  EXPECT_FALSE(ReadJson(truth / "tracker.json").contains("artefacts"));
}

TEST(TrackerArtefactsOptions, CheckNamesTheFieldAndTheRule) {
  auto message = [](auto change) {
    sim::TrackerArtefactOptions options;
    change(options);
    try {
      options.Check();
    } catch (const OptionsError& error) {
      return std::string(error.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message([](auto& o) { o.spike_min_mm = 0; }).find("tracker_artefacts.spike_min_mm"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.swap_max_frames = 1; }).find("swap_max_frames = 1 must be >= swap_min_frames"),
            std::string::npos);
  EXPECT_NE(message([](auto& o) { o.cheek_return_yaw_deg = 20; }).find("cheek_return_yaw_deg"), std::string::npos);
  EXPECT_NE(message([](auto& o) { o.swap_probability = 1.5; }).find("swap_probability"), std::string::npos);
  EXPECT_EQ(message([](auto&) {}), "accepted");
  // The option table's defaults are the struct's and each accepted by its row.
  const auto& table = sim::TrackerArtefactOptionTable();
  for (const auto& row : table.rows()) EXPECT_EQ(row.Violation(table.DefaultOf(row)), "") << row.name;
}

}  // namespace
}  // namespace facecap::test
