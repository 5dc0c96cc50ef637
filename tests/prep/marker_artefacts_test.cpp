// The marker-artefact stage (prep/marker_artefacts.h) against the simulator's truth: a realistic
// session whose labelled stream carries label swaps, lip spikes and whole-face jumps
// (sim/tracker_artefacts.h, here at raised rates so every kind occurs often), the same session
// without them (same noise and gaps: the artefacts draw from a stream of their own), and the
// simple actor's session, which has none. docs/prep-marker-artefacts.md quotes the printed
// figures.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/registry.h"
#include "prep/head_frame.h"
#include "prep/marker_artefacts.h"
#include "prep/pipeline.h"
#include "prep/pipeline_options.h"
#include "tests/prep/head_pose_error.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using prep::PrepTake;
using prep::SessionContext;

constexpr double kRadToDeg = 180.0 / M_PI;

// One row of truth/<take>/artefacts.csv.
struct TrueArtefact {
  std::string kind;
  std::int64_t first = 0, frames = 0;  // 0-based rows
  std::vector<std::string> markers;
};

std::vector<TrueArtefact> ReadArtefacts(const fs::path& file, std::int64_t first_frame_number) {
  std::vector<TrueArtefact> out;
  std::istringstream in(ReadText(file));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "kind,first_frame,frames,markers,magnitude_mm,rotation_deg");
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream row(line);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
    if (fields.size() != 6) continue;
    TrueArtefact a{fields[0], std::stoll(fields[1]) - first_frame_number, std::stoll(fields[2]), {}};
    std::stringstream names(fields[3]);
    for (std::string name; std::getline(names, name, '+');) a.markers.push_back(name);
    out.push_back(a);
  }
  return out;
}

PrepTake LoadTake(const fs::path& session, const std::string& id) {
  SessionContext where;
  where.session_dir = session;
  return prep::LoadPrepTake(where, id, /*unlabelled=*/false);
}

std::vector<std::string> TakeIds(const fs::path& session) {
  std::vector<std::string> ids;
  for (const auto& entry : fs::directory_iterator(session / "takes")) ids.push_back(entry.path().filename().string());
  std::sort(ids.begin(), ids.end());
  return ids;
}

Eigen::Matrix3d PoseRotation(const Eigen::MatrixXd& pose, Eigen::Index row, Eigen::Index first_column) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = pose(row, first_column + 3 * i + j);
  return r;
}

// The true lab position of `column`'s marker at frame f.
Eigen::Vector3d TrueLab(const Csv& pose, const Csv& head, int layout_index, std::int64_t f) {
  return PoseRotation(pose.values, f, 1) * head.values.block<1, 3>(f, 1 + 3 * layout_index).transpose() +
         pose.values.block<1, 3>(f, 10).transpose();
}

sim::SimulationOptions ArtefactSession(const fs::path& out, bool artefacts) {
  sim::SimulationOptions options =
      SmallSession(out, 4, {Emotion::kNeutral, Emotion::kHappy, Emotion::kSurprised, Emotion::kAngry}, Seed());
  options.actor_model = sim::ActorModel::kRealistic;
  options.audio_rate_hz = 16000;  // the audio is not what these tests look at
  options.artefacts.enabled = artefacts;
  // Raised rates, so every kind is seen often enough to measure (defaults: docs/simulator.md).
  options.artefacts.swap_probability = 0.9;
  options.artefacts.spike_rate_hz = 3.0;
  options.artefacts.jump_rate_hz = 0.6;
  return options;
}

class MarkerArtefacts : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    sim::Simulate(ArtefactSession(dir_->path() / "artefacts", true));
    sim::Simulate(ArtefactSession(dir_->path() / "clean", false));
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path Artefacts() { return dir_->path() / "artefacts"; }
  static fs::path Clean() { return dir_->path() / "clean"; }
  static TempDir* dir_;
};
TempDir* MarkerArtefacts::dir_ = nullptr;

// One take of the artefact session as prep loads it, with its truth: head pose, head-frame
// markers and the artefacts the simulator put in.
struct TakeWithTruth {
  Csv pose, head;
  PrepTake take;
  std::vector<TrueArtefact> artefacts;
};
TakeWithTruth LoadWithTruth(const fs::path& session, const std::string& id) {
  const fs::path truth = session / "truth" / id;
  TakeWithTruth out{ReadCsv(truth / "head_pose.csv"), ReadCsv(truth / "markers_head.csv"), LoadTake(session, id), {}};
  out.artefacts = ReadArtefacts(truth / "artefacts.csv", out.take.lab.first_frame);
  return out;
}

TEST_F(MarkerArtefacts, SwapsSpikesAndJumpsAreFoundAgainstTruth) {
  const SessionContext context = prep::LoadSessionContext(Artefacts());
  std::int64_t swap_frames = 0, swap_repaired = 0, exchanged_frames = 0, false_exchanged = 0;
  std::int64_t gap_swap_frames = 0, gap_swap_repaired = 0;
  std::int64_t spike_samples = 0, spike_removed = 0, samples = 0, false_removed = 0, edge_samples = 0, edge_removed = 0;
  int jumps = 0, jumps_found = 0, jumps_exact = 0, false_jumps = 0, edge_jumps = 0;
  for (const auto& id : TakeIds(Artefacts())) {
    SCOPED_TRACE(id);
    auto [pose, head, take, truths] = LoadWithTruth(Artefacts(), id);
    const core::Take recorded = take.lab;
    const prep::MarkerArtefactSummary summary = prep::RepairMarkerArtefacts(take.lab, {});
    const std::int64_t frames = take.lab.frame_count();
    auto column = [&](const std::string& name) { return take.lab.FindMarker(name); };
    // Swaps: a true swap frame (both markers present) is repaired when each column again holds
    // its own marker (nearer its own truth than the other's).
    std::set<std::pair<int, std::int64_t>> true_swapped;  // (column, frame)
    std::set<std::pair<int, std::int64_t>> spiked, edge_spiked;
    std::vector<char> jumped(static_cast<std::size_t>(frames), 0);
    for (const auto& a : truths) {
      if (a.kind == "swap") {
        const int i = column(a.markers[0]), j = column(a.markers[1]);
        const int li = context.layout.Find(a.markers[0]), lj = context.layout.Find(a.markers[1]);
        for (std::int64_t f = a.first; f < a.first + a.frames; ++f) {
          true_swapped.insert({i, f});
          true_swapped.insert({j, f});
          const Eigen::Vector3d ti = TrueLab(pose, head, li, f), tj = TrueLab(pose, head, lj, f);
          auto own = [&](int c, const Eigen::Vector3d& mine, const Eigen::Vector3d& other) {
            return take.lab.IsPresent(f, c) &&
                   (take.lab.Position(f, c).cast<double>() - mine).norm() < (take.lab.Position(f, c).cast<double>() - other).norm();
          };
          // A swap into a gap: one marker occluded, its partner's sample recorded under its label.
          // Repaired when the one sample is back in its own column and the other column is empty.
          if (recorded.IsPresent(f, i) != recorded.IsPresent(f, j)) {
            const bool i_seen = !recorded.IsPresent(f, i);  // i's sample was recorded in j's column
            ++gap_swap_frames;
            gap_swap_repaired += i_seen ? own(i, ti, tj) && !take.lab.IsPresent(f, j) : own(j, tj, ti) && !take.lab.IsPresent(f, i);
          }
          if (!recorded.IsPresent(f, i) || !recorded.IsPresent(f, j)) continue;
          ++swap_frames;
          // A swapped sample that a later check made a gap is not a repaired one.
          if (own(i, ti, tj) && own(j, tj, ti)) ++swap_repaired;
        }
      } else if (a.kind == "spike") {
        const int m = column(a.markers[0]);
        // A spike can only be told from movement with neighbours on both sides (3 each side, as
        // the check uses); those at the take's ends or beside a gap are counted apart.
        bool checkable = true;
        for (std::int64_t k = 1; k <= 3; ++k)
          checkable = checkable && a.first - k >= 0 && a.first + a.frames - 1 + k < frames &&
                      recorded.IsPresent(a.first - k, m) && recorded.IsPresent(a.first + a.frames - 1 + k, m);
        for (std::int64_t f = a.first; f < a.first + a.frames; ++f)
          if (recorded.IsPresent(f, m)) (checkable ? spiked : edge_spiked).insert({m, f});
      } else if (a.kind == "jump") {
        // Its steps in and out need frames on both sides (the median window, the predictions).
        if (a.first < 4 || a.first + a.frames + 4 > frames) {
          ++edge_jumps;
          for (std::int64_t f = a.first; f < a.first + a.frames; ++f) jumped[static_cast<std::size_t>(f)] = 1;
          continue;
        }
        ++jumps;
        for (std::int64_t f = a.first; f < a.first + a.frames; ++f) jumped[static_cast<std::size_t>(f)] = 1;
        bool found = false, exact = false;
        for (const auto& b : summary.found)
          if (b.kind == "jump" && b.first_frame < a.first + a.frames && a.first < b.first_frame + b.frames) {
            found = true;
            exact = exact || (b.first_frame == a.first && b.frames == a.frames);
          }
        jumps_found += found;
        jumps_exact += exact;
      }
    }
    for (const auto& b : summary.found) {
      if (b.kind == "swap")
        for (std::int64_t f = b.first_frame; f < b.first_frame + b.frames; ++f) {
          ++exchanged_frames;
          if (!true_swapped.count({b.markers[0], f})) ++false_exchanged;
        }
      if (b.kind == "jump") {
        bool real = false;
        for (std::int64_t f = b.first_frame; f < b.first_frame + b.frames; ++f) real = real || jumped[static_cast<std::size_t>(f)];
        false_jumps += !real;
      }
    }
    for (std::int64_t f = 0; f < frames; ++f)
      for (int m = 0; m < take.lab.marker_count(); ++m) {
        if (!recorded.IsPresent(f, m)) continue;
        ++samples;
        const bool removed = !take.lab.IsPresent(f, m);
        if (spiked.count({m, f})) {
          ++spike_samples;
          spike_removed += removed;
        } else if (edge_spiked.count({m, f})) {
          ++edge_samples;
          edge_removed += removed;
        } else if (removed && !true_swapped.count({m, f})) {  // a swap into a gap empties the column it was in
          ++false_removed;
        }
      }
  }
  const double swap_share = static_cast<double>(swap_repaired) / std::max<std::int64_t>(1, swap_frames);
  const double false_swap_share = static_cast<double>(false_exchanged) / std::max<std::int64_t>(1, exchanged_frames);
  const double spike_share = static_cast<double>(spike_removed) / std::max<std::int64_t>(1, spike_samples);
  const double false_removal_share = static_cast<double>(false_removed) / std::max<std::int64_t>(1, samples);
  std::printf("swaps: %lld of %lld true swap frames repaired (%.1f %%); %lld of %lld exchanged frames not swapped "
              "(%.2f %%)\n",
              static_cast<long long>(swap_repaired), static_cast<long long>(swap_frames), 100 * swap_share,
              static_cast<long long>(false_exchanged), static_cast<long long>(exchanged_frames), 100 * false_swap_share);
  std::printf("swaps into a gap (one of the pair occluded): %lld of %lld frames repaired\n",
              static_cast<long long>(gap_swap_repaired), static_cast<long long>(gap_swap_frames));
  std::printf("spikes: %lld of %lld spike samples removed (%.1f %%); %lld of %lld other samples removed (%.3f %%)\n",
              static_cast<long long>(spike_removed), static_cast<long long>(spike_samples), 100 * spike_share,
              static_cast<long long>(false_removed), static_cast<long long>(samples), 100 * false_removal_share);
  std::printf("spikes at a take's end or beside a gap (no neighbours on one side): %lld of %lld samples removed\n",
              static_cast<long long>(edge_removed), static_cast<long long>(edge_samples));
  std::printf("jumps: %d of %d found, %d with exactly their frames; %d found where there was none; %d more within 4 "
              "frames of a take's end\n",
              jumps_found, jumps, jumps_exact, false_jumps, edge_jumps);
  ASSERT_GT(swap_frames, 100);
  ASSERT_GT(spike_samples, 100);
  ASSERT_GE(jumps, 5);
  EXPECT_GE(swap_share, 0.95);
  EXPECT_LT(false_swap_share, 0.01);
  EXPECT_GE(gap_swap_repaired, 0.9 * static_cast<double>(gap_swap_frames));  // few here: SwapsIntoAGap…
  EXPECT_GE(spike_share, 0.95);
  EXPECT_LT(false_removal_share, 0.005);
  EXPECT_GE(jumps_found, 0.95 * jumps);
  EXPECT_GE(jumps_exact, 0.9 * jumps);
  EXPECT_EQ(false_jumps, 0);
}

using Errors = HeadPoseErrors;

void Accumulate(const PrepTake& take, const SessionContext& context, const fs::path& truth, Errors& e) {
  const Csv pose = ReadCsv(truth / "head_pose.csv"), head = ReadCsv(truth / "markers_head.csv");
  for (std::int64_t f = 0; f < take.lab.frame_count(); ++f)
    if (!std::isnan(take.head_residual_mm[static_cast<std::size_t>(f)])) e.Add(take, context, pose, head, f);
}

// After the stage and the gap filler, the head pose and the face markers are about as good as
// on the same session recorded without artefacts; without the stage they are not.
TEST_F(MarkerArtefacts, HeadPoseAndFaceAfterRepairAreCloseToTheCleanSession) {
  const SessionContext context = prep::LoadSessionContext(Artefacts());
  Errors repaired, unrepaired, clean;
  std::int64_t clean_changed = 0;
  for (const auto& id : TakeIds(Artefacts())) {
    PrepTake with = LoadTake(Artefacts(), id), without = with, baseline = LoadTake(Clean(), id);
    prep::RunMarkerArtefacts(with, context, {});
    clean_changed += prep::RunMarkerArtefacts(baseline, context, {}).changed_samples;
    for (PrepTake* take : {&with, &without, &baseline}) {
      prep::RunHeadFrame(*take, context, {});
      prep::RunGapFill(*take, context, {});
    }
    Accumulate(with, context, Artefacts() / "truth" / id, repaired);
    Accumulate(without, context, Artefacts() / "truth" / id, unrepaired);
    Accumulate(baseline, context, Clean() / "truth" / id, clean);
  }
  auto print = [](const char* what, const Errors& e) {
    std::printf("%-34s rotation %.3f deg, translation %.3f mm, face %.3f mm (%lld poses)\n", what, e.RotationDeg(),
                e.TranslationMm(), e.FaceMm(), static_cast<long long>(e.poses));
  };
  print("without artefacts", clean);
  print("with artefacts, not repaired", unrepaired);
  print("with artefacts, repaired", repaired);
  std::printf("ratios repaired / clean: rotation %.2f, translation %.2f, face %.2f; samples changed on the clean "
              "session: %lld\n",
              repaired.RotationDeg() / clean.RotationDeg(), repaired.TranslationMm() / clean.TranslationMm(),
              repaired.FaceMm() / clean.FaceMm(), static_cast<long long>(clean_changed));
  ASSERT_GT(clean.poses, 1000);
  // The pose comes back to the clean session's (rotation 0.94–1.01 x on seeds 20261212, 1, 3); the
  // face markers to 1.00–1.04 x: the spikes' samples and the far cheek are gap-filled, not measured.
  EXPECT_LE(repaired.RotationDeg(), 1.1 * clean.RotationDeg());
  EXPECT_LE(repaired.TranslationMm(), 1.1 * clean.TranslationMm());
  EXPECT_LE(repaired.FaceMm(), 1.35 * clean.FaceMm());
  EXPECT_GT(unrepaired.FaceMm(), 1.5 * clean.FaceMm());
}

// A swap while one marker of the pair is occluded: the occluded marker's partner is recorded under
// its label and the partner's own column is empty (found on seed 1's realistic session: a lower
// lip hidden by the opening mouth took the upper lip's label; the gap fill ran through it). Each
// true swap inside a take gets the second marker of its pair occluded, in turn over the whole swap
// and 5 frames either side, over its first half and the 5 frames before, and over its second half
// and the 5 frames after; its frames must come back in their own columns, the occluded one empty.
TEST_F(MarkerArtefacts, SwapsIntoAGapAreMovedBack) {
  const SessionContext context = prep::LoadSessionContext(Artefacts());
  std::int64_t frames_checked = 0, repaired = 0, repaired_without = 0, case_frames[3] = {0, 0, 0}, case_repaired[3] = {0, 0, 0};
  int case_index = 0;
  for (const auto& id : TakeIds(Artefacts())) {
    SCOPED_TRACE(id);
    auto [pose, head, take, truths] = LoadWithTruth(Artefacts(), id);
    core::Take occluded = take.lab;
    const std::int64_t frames = occluded.frame_count();
    struct Case {
      TrueArtefact swap;
      std::int64_t from, to;  // the second marker is occluded on [from, to)
      int kind;
    };
    std::vector<Case> cases;
    for (const auto& a : truths) {
      if (a.kind != "swap" || a.first < 12 || a.first + a.frames + 12 >= frames || a.frames < 2) continue;
      // Swaps of one pair that overlap another case's occlusion would test two things at once.
      bool clear = true;
      for (const auto& c : cases) clear = clear && (a.first + a.frames + 8 < c.from || c.to + 8 < a.first);
      if (!clear) continue;
      const int kind = case_index++ % 3;
      const std::int64_t half = a.first + a.frames / 2;
      cases.push_back({a, kind == 2 ? half : a.first - 5, kind == 1 ? half : a.first + a.frames + 5, kind});
    }
    for (const auto& c : cases) {
      const int i = occluded.FindMarker(c.swap.markers[0]), j = occluded.FindMarker(c.swap.markers[1]);
      // The true j is occluded: inside the swap its sample is the one in i's column.
      for (std::int64_t f = c.from; f < c.to; ++f)
        occluded.SetMissing(f, f >= c.swap.first && f < c.swap.first + c.swap.frames ? i : j);
    }
    const core::Take recorded = occluded;
    prep::RepairMarkerArtefacts(occluded, {});
    for (const auto& c : cases) {
      const int i = occluded.FindMarker(c.swap.markers[0]), j = occluded.FindMarker(c.swap.markers[1]);
      const int li = context.layout.Find(c.swap.markers[0]), lj = context.layout.Find(c.swap.markers[1]);
      for (std::int64_t f = c.swap.first; f < c.swap.first + c.swap.frames; ++f) {
        if (!recorded.IsPresent(f, i) && !recorded.IsPresent(f, j)) continue;
        const Eigen::Vector3d ti = TrueLab(pose, head, li, f), tj = TrueLab(pose, head, lj, f);
        auto own = [&](const core::Take& t, int column, const Eigen::Vector3d& mine, const Eigen::Vector3d& other) {
          return t.IsPresent(f, column) &&
                 (t.Position(f, column).cast<double>() - mine).norm() < (t.Position(f, column).cast<double>() - other).norm();
        };
        const bool j_hidden = f >= c.from && f < c.to;
        auto right = [&](const core::Take& t) { return own(t, i, ti, tj) && (j_hidden ? !t.IsPresent(f, j) : own(t, j, tj, ti)); };
        ++frames_checked;
        ++case_frames[c.kind];
        repaired += right(occluded);
        case_repaired[c.kind] += right(occluded);
        repaired_without += right(recorded);
      }
    }
  }
  std::printf("swaps into a gap: %lld of %lld swapped frames repaired (whole swap hidden %lld / %lld, its start %lld / "
              "%lld, its end %lld / %lld)\n",
              static_cast<long long>(repaired), static_cast<long long>(frames_checked), static_cast<long long>(case_repaired[0]),
              static_cast<long long>(case_frames[0]), static_cast<long long>(case_repaired[1]),
              static_cast<long long>(case_frames[1]), static_cast<long long>(case_repaired[2]),
              static_cast<long long>(case_frames[2]));
  ASSERT_GT(frames_checked, 100);
  for (int kind = 0; kind < 3; ++kind) ASSERT_GT(case_frames[kind], 30) << kind;
  EXPECT_EQ(repaired_without, 0) << "the recorded swaps are swapped";
  for (int kind = 0; kind < 3; ++kind) EXPECT_GE(case_repaired[kind], 0.85 * static_cast<double>(case_frames[kind])) << kind;
}

// In prep the stage runs first in the head stage: its counts are in the report and in take.json,
// and its options are prep's (config names under marker_artefacts.).
// A swap that starts or ends at a dropped frame (nothing measured: every marker missing) still
// shows its boundary: the check steps over the missing frame. Each true swap inside a take gets
// the frame before its first and the frame of its end dropped; its frames must come back as
// often as without (found on seed 1's realistic session: such swaps were left as recorded).
TEST_F(MarkerArtefacts, SwapsNextToDroppedFramesAreStillRepaired) {
  const SessionContext context = prep::LoadSessionContext(Artefacts());
  std::int64_t swap_frames = 0, repaired = 0, repaired_without = 0;
  for (const auto& id : TakeIds(Artefacts())) {
    SCOPED_TRACE(id);
    auto [pose, head, take, truths] = LoadWithTruth(Artefacts(), id);
    core::Take dropped = take.lab, kept = take.lab;
    const std::int64_t frames = dropped.frame_count();
    std::vector<TrueArtefact> swaps;
    for (const auto& a : truths)
      if (a.kind == "swap" && a.first >= 8 && a.first + a.frames + 8 < frames) swaps.push_back(a);
    for (const auto& a : swaps)
      for (const std::int64_t f : {a.first - 1, a.first + a.frames})
        for (int m = 0; m < dropped.marker_count(); ++m) {
          dropped.SetMissing(f, m);
          kept.SetMissing(f, m);
        }
    prep::RepairMarkerArtefacts(dropped, {});
    for (const auto& a : swaps) {
      const int i = dropped.FindMarker(a.markers[0]), j = dropped.FindMarker(a.markers[1]);
      const int li = context.layout.Find(a.markers[0]), lj = context.layout.Find(a.markers[1]);
      for (std::int64_t f = a.first; f < a.first + a.frames; ++f) {
        if (!kept.IsPresent(f, i) || !kept.IsPresent(f, j)) continue;
        ++swap_frames;
        const Eigen::Vector3d ti = TrueLab(pose, head, li, f), tj = TrueLab(pose, head, lj, f);
        auto own = [&](const core::Take& t, int c, const Eigen::Vector3d& mine, const Eigen::Vector3d& other) {
          return t.IsPresent(f, c) &&
                 (t.Position(f, c).cast<double>() - mine).norm() < (t.Position(f, c).cast<double>() - other).norm();
        };
        if (own(dropped, i, ti, tj) && own(dropped, j, tj, ti)) ++repaired;
        if (own(take.lab, i, ti, tj) && own(take.lab, j, tj, ti)) ++repaired_without;  // as recorded: still swapped
      }
    }
  }
  std::printf("swaps beside dropped frames: %lld of %lld swapped frames repaired\n", static_cast<long long>(repaired),
              static_cast<long long>(swap_frames));
  ASSERT_GT(swap_frames, 100);
  EXPECT_EQ(repaired_without, 0) << "the recorded swaps are swapped";
  EXPECT_GE(repaired, 0.9 * static_cast<double>(swap_frames));
}

TEST_F(MarkerArtefacts, PrepReportsTheCountsInTheSummaryAndTheHistory) {
  prep::PrepOptions options;
  options.stages = {prep::Stage::kHeadFrame};
  options.threads = 2;
  options.take_ids = {"s001-happy-1", "s002-angry-1"};
  ASSERT_NE(prep::PrepOptionTable().Find("marker_artefacts.spike_k"), nullptr);
  const prep::PrepReport report = prep::RunPrep(Artefacts(), options);
  ASSERT_EQ(report.takes.size(), 2u);
  for (const auto& take : report.takes) {
    SCOPED_TRACE(take.id);
    EXPECT_TRUE(take.ok) << take.error;
    ASSERT_TRUE(take.stages.contains("artefacts"));
    const auto& counts = take.stages["artefacts"];
    EXPECT_GT(counts["spikes"].get<int>() + counts["swaps"].get<int>() + counts["jumps"].get<int>(), 0);
    const core::TakeInfo info = core::TakeInfo::Load(Artefacts() / "takes" / take.id / "take.json");
    bool step = false, summary = false;
    for (const auto& entry : info.history) {
      step = step || (entry.stage == core::Stage::kHeadFrame && entry.details.value("step", "") == "marker artefacts" &&
                      entry.details["spikes"] == counts["spikes"]);
      summary = summary || (entry.stage == core::Stage::kPrep && entry.details["stages"]["artefacts"] == counts);
    }
    EXPECT_TRUE(step);
    EXPECT_TRUE(summary);
    EXPECT_EQ(report.options["marker_artefacts"]["spike_k"], 8.0);
  }
}

// The simple actor's sessions carry no artefacts: the stage changes nothing at all.
TEST(MarkerArtefactsClean, TheSimpleActorsSessionComesOutUnchanged) {
  TempDir dir;
  for (std::uint64_t seed : {Seed(), Seed() + 1}) {
    const fs::path session = dir.path() / ("simple" + std::to_string(seed));
    sim::SimulationOptions options = SmallSession(session, 5, {Emotion::kNeutral, Emotion::kHappy, Emotion::kAngry}, seed);
    options.audio_rate_hz = 16000;
    sim::Simulate(options);
    const SessionContext context = prep::LoadSessionContext(session);
    std::int64_t changed = 0, found = 0;
    for (const auto& id : TakeIds(session)) {
      PrepTake take = LoadTake(session, id);
      const core::Take recorded = take.lab;
      const auto summary = prep::RunMarkerArtefacts(take, context, {});
      changed += summary.changed_samples;
      found += static_cast<std::int64_t>(summary.found.size());
      EXPECT_TRUE(take.lab.positions.isApprox(recorded.positions) || take.lab.positions.hasNaN()) << id;
      for (std::int64_t f = 0; f < recorded.frame_count(); ++f)
        for (int m = 0; m < recorded.marker_count(); ++m)
          if (recorded.IsPresent(f, m)) {
            ASSERT_TRUE(take.lab.IsPresent(f, m)) << id << " frame " << f << " " << recorded.marker_names[m];
            ASSERT_EQ(take.lab.Position(f, m), recorded.Position(f, m)) << id << " frame " << f;
          }
      EXPECT_EQ(take.info.history.back().details["step"], "marker artefacts");
    }
    std::printf("simple actor, seed %llu: %lld artefacts found, %lld samples changed\n",
                static_cast<unsigned long long>(seed), static_cast<long long>(found), static_cast<long long>(changed));
    EXPECT_EQ(changed, 0);
    EXPECT_EQ(found, 0);
  }
}

// Takes the checks must survive: no markers, every marker missing, one frame, NaNs in odd places.
TEST(MarkerArtefactsRobustness, EmptyMissingShortAndNanTakesDoNotBreakIt) {
  auto run = [](core::Take take) { return prep::RepairMarkerArtefacts(take, {}); };
  EXPECT_EQ(run(core::Take({}, 100, 60.0)).changed_samples, 0);
  core::Take missing({"a", "b", "c"}, 200, 60.0);
  EXPECT_EQ(run(missing).changed_samples, 0);
  core::Take one({"a", "b"}, 1, 60.0);
  one.Position(0, 0) = Eigen::Vector3f(1, 2, 3);
  one.flags(0, 0) = core::kMeasured;
  EXPECT_EQ(run(one).changed_samples, 0);
  // Smooth motion with NaN coordinates sprinkled in (present flags left on, as a damaged file might).
  core::Take nans({"a", "b", "c", "d"}, 300, 60.0);
  std::mt19937_64 rng = Rng(7);
  std::normal_distribution<float> noise(0.0f, 0.2f);
  for (std::int64_t f = 0; f < 300; ++f)
    for (int m = 0; m < 4; ++m) {
      nans.Position(f, m) = Eigen::Vector3f(30.0f * m + 10.0f * std::sin(0.05f * f) + noise(rng), noise(rng), noise(rng));
      nans.flags(f, m) = core::kMeasured;
    }
  for (std::int64_t f = 5; f < 300; f += 17) nans.Position(f, static_cast<int>(f % 4))(f % 3) = std::numeric_limits<float>::quiet_NaN();
  const auto summary = run(nans);
  EXPECT_EQ(summary.spikes, 0);
  EXPECT_EQ(summary.swaps, 0);
  EXPECT_EQ(summary.jumps, 0);
  prep::MarkerArtefactOptions bad;
  bad.spike_k = 0;
  try {
    bad.Check();
    ADD_FAILURE() << "spike_k = 0 accepted";
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("marker_artefacts.spike_k"), std::string::npos) << error.what();
  }
}

// Real trackers' files (body markers, not faces): what the checks find there, printed for
// docs/prep-marker-artefacts.md; they must not tear the takes apart.
TEST(MarkerArtefactsReal, RealTakesKeepAlmostAllSamples) {
  const auto root = RealDataDir();
  if (!root) GTEST_SKIP() << "real third-party data not found: set FACECAP_REAL_DATA";
  int measured = 0;
  for (const char* file : {"c3d/c3d.org/sample01/Eb015pr.c3d", "trc/Gait.trc", "trc/ballet_reduced.trc",
                           "c3d/qtm/Qualisys.c3d", "c3d/c3d.org/sample02/pc_real.c3d"}) {
    const fs::path path = *root / file;
    if (!fs::exists(path)) continue;
    core::Take take = io::ReadTake(path);
    const std::int64_t present_before = static_cast<std::int64_t>(take.PresentFraction() * take.frame_count() * take.marker_count() + 0.5);
    const auto s = prep::RepairMarkerArtefacts(take, {});
    std::printf("%s (%d markers, %lld frames, %.0f Hz): noise scale %.3f mm; %d jumps (%lld frames), %d swaps (%lld "
                "frames), %d spikes (%lld samples) — %.3f %% of %lld samples changed\n",
                file, take.marker_count(), static_cast<long long>(take.frame_count()), take.rate_hz, s.noise_scale_mm,
                s.jumps, static_cast<long long>(s.jump_frames), s.swaps, static_cast<long long>(s.swap_frames), s.spikes,
                static_cast<long long>(s.spike_samples), 100.0 * s.changed_samples / std::max<std::int64_t>(1, present_before),
                static_cast<long long>(present_before));
    std::vector<prep::FoundArtefact> largest = s.found;
    std::sort(largest.begin(), largest.end(), [](const auto& a, const auto& b) { return a.magnitude_mm > b.magnitude_mm; });
    for (std::size_t k = 0; k < std::min<std::size_t>(3, largest.size()); ++k)
      std::printf("  largest: %s %s%s%s frame %lld + %lld, %.1f mm\n", largest[k].kind.c_str(),
                  largest[k].markers.empty() ? "all" : take.marker_names[static_cast<std::size_t>(largest[k].markers[0])].c_str(),
                  largest[k].markers.size() > 1 ? " / " : "",
                  largest[k].markers.size() > 1 ? take.marker_names[static_cast<std::size_t>(largest[k].markers[1])].c_str() : "",
                  static_cast<long long>(largest[k].first_frame), static_cast<long long>(largest[k].frames), largest[k].magnitude_mm);
    // Body markers move faster than a face's; what is flagged there must stay a small share.
    EXPECT_LT(s.changed_samples, 0.02 * present_before) << file;
    ++measured;
  }
  if (measured == 0) GTEST_SKIP() << "none of the real takes found under " << root->string();
}

}  // namespace
}  // namespace facecap::test
