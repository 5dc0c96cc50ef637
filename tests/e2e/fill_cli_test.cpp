// `facecap fill` through the real binary: a take with gaps cut into it filled to C3D and to TRC,
// re-read by the C3D and TRC readers (the same values), the flags side file applied to the re-read
// take (filled samples marked, measured ones untouched), the per-gap report, a Motive CSV input,
// the overwrite rule, and bad options refused by the flag's name; prep takes the same flags.
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/io/c3d.h"
#include "core/io/trc.h"
#include "core/take_info.h"
#include "tests/e2e/e2e_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

struct Cut {
  int marker;
  std::int64_t first, frames;
};

class FillCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new TempDir();
    const BoundedRun sim = RunFacecap({"simulate", "--out", (root_->path() / "session").string(), "--sentences", "1",
                                    "--emotions", "happy", "--seed", "5", "--quiet"});
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
    core::Take take = io::ReadC3d(root_->path() / "session" / "takes" / "s001-happy-1" / "markers.c3d");
    original_ = new core::Take(take);
    // Gaps of 0.2 and 0.5 s in two lip markers, where the simulator left them present.
    for (const auto& [name, seconds] : {std::pair{"UpperLipMid", 0.2}, std::pair{"LowerLipMid", 0.5}}) {
      const int m = take.FindMarker(name);
      ASSERT_GE(m, 0);
      const auto frames = static_cast<std::int64_t>(std::lround(seconds * take.rate_hz));
      for (std::int64_t s = 10; s + frames + 10 < take.frame_count(); ++s) {
        bool clean = true;
        for (std::int64_t f = s - 5; f < s + frames + 5 && clean; ++f) clean = take.IsPresent(f, m);
        if (!clean) continue;
        for (std::int64_t f = s; f < s + frames; ++f) take.SetMissing(f, m);
        cuts_.push_back({m, s, frames});
        break;
      }
    }
    ASSERT_EQ(cuts_.size(), 2u);
    io::WriteC3d(take, Input());
  }
  static void TearDownTestSuite() {
    delete original_;
    delete root_;
  }
  static fs::path Input() { return root_->path() / "gappy.c3d"; }

  static void ExpectRefused(const std::vector<std::string>& args, const std::string& expected) {
    const BoundedRun run = RunFacecap(args);
    EXPECT_EQ(run.exit_code, 1) << run.output;
    EXPECT_NE(run.output.find(expected), std::string::npos) << "expected \"" << expected << "\" in: " << run.output;
  }

  static TempDir* root_;
  static core::Take* original_;
  static std::vector<Cut> cuts_;
  TempDir dir_;
};
TempDir* FillCli::root_ = nullptr;
core::Take* FillCli::original_ = nullptr;
std::vector<Cut> FillCli::cuts_;

TEST_F(FillCli, FillsWritesFlagsAndReportsEveryGap) {
  const fs::path out = dir_ / "filled.c3d", report = dir_ / "report.json";
  const BoundedRun run = RunFacecap({"fill", Input().string(), out.string(), "--max-gap", "1.5", "--report", report.string()});
  ASSERT_EQ(run.exit_code, 0) << run.output;
  core::Take filled = io::ReadC3d(out);
  ASSERT_EQ(filled.frame_count(), original_->frame_count());
  // The flags side file on the re-read take: C3D itself cannot say "filled".
  const nlohmann::json flags = nlohmann::json::parse(ReadText(out.string() + ".flags.json"));
  EXPECT_EQ(flags["format"], "facecap-sample-flags");
  std::vector<core::FlagRun> runs;
  for (const auto& r : flags["runs"]) runs.push_back({r["marker"], r["first"], r["frames"], r["flags"].get<std::uint8_t>()});
  EXPECT_GT(core::ApplyFlagRuns(runs, filled), 0);
  for (const Cut& cut : cuts_)
    for (std::int64_t f = cut.first; f < cut.first + cut.frames; ++f) {
      ASSERT_TRUE(filled.IsPresent(f, cut.marker)) << f;
      EXPECT_EQ(filled.flags(f, cut.marker), core::kFilled);
      // Filled within a few mm of what the simulator measured there.
      EXPECT_LT((filled.Position(f, cut.marker) - original_->Position(f, cut.marker)).norm(), 3.0f) << f;
    }
  // Measured samples are untouched and stay measured.
  for (std::int64_t f = 0; f < filled.frame_count(); f += 7)
    for (int m = 0; m < filled.marker_count(); ++m)
      if (original_->IsPresent(f, m) && !(m == cuts_[0].marker || m == cuts_[1].marker)) {
        EXPECT_EQ(filled.Position(f, m), original_->Position(f, m));
        EXPECT_EQ(filled.flags(f, m), core::kMeasured);
      }
  // The report: each cut gap with its method and validation errors, never above PCHIP's.
  const nlohmann::json r = nlohmann::json::parse(ReadText(report));
  int found = 0;
  for (const auto& gap : r["gaps"]) {
    ASSERT_TRUE(gap.contains("marker") && gap.contains("first") && gap.contains("frames") && gap.contains("method"));
    if (gap["filled"] && !gap["validation_rmse_mm"].is_null()) {
      EXPECT_LE(gap["validation_rmse_mm"].get<double>(), gap["pchip_validation_rmse_mm"].get<double>() + 1e-9);
    }
    for (const Cut& cut : cuts_)
      if (gap["marker"] == original_->marker_names[cut.marker] && gap["first"] == cut.first) {
        ++found;
        EXPECT_EQ(gap["frames"], cut.frames);
        EXPECT_TRUE(gap["filled"]);
        EXPECT_GT(gap["validation_gaps"].get<int>(), 0);
      }
  }
  EXPECT_EQ(found, 2) << r.dump(1);

  // The same fill to TRC: a second reader shows the same values (TRC keeps 5 decimals of mm).
  const fs::path trc = dir_ / "filled.trc";
  ASSERT_EQ(RunFacecap({"fill", Input().string(), trc.string(), "--max-gap", "1.5", "--quiet"}).exit_code, 0);
  const core::Take as_trc = io::ReadTrc(trc);
  for (const Cut& cut : cuts_)
    for (std::int64_t f = cut.first; f < cut.first + cut.frames; ++f)
      EXPECT_LT((as_trc.Position(f, cut.marker) - filled.Position(f, cut.marker)).norm(), 1e-3f);
  // Filling the filled file again keeps its flags (read from its side file) and changes nothing.
  const fs::path again = dir_ / "again.c3d";
  ASSERT_EQ(RunFacecap({"fill", out.string(), again.string(), "--quiet"}).exit_code, 0);
  const nlohmann::json again_flags = nlohmann::json::parse(ReadText(again.string() + ".flags.json"));
  EXPECT_EQ(again_flags["runs"], flags["runs"]);
}

TEST_F(FillCli, MethodsAndMarkersAreHonoured) {
  const fs::path out = dir_ / "pchip.c3d", report = dir_ / "pchip.json";
  const std::string only = original_->marker_names[cuts_[0].marker];
  ASSERT_EQ(RunFacecap({"fill", Input().string(), out.string(), "--method", "pchip", "--markers", only, "--report",
                     report.string(), "--quiet"})
                .exit_code,
            0);
  const nlohmann::json r = nlohmann::json::parse(ReadText(report));
  for (const auto& gap : r["gaps"]) {
    EXPECT_EQ(gap["marker"], only);
    if (gap["filled"]) {
      EXPECT_EQ(gap["method"], "pchip");
    }
  }
  const core::Take filled = io::ReadC3d(out);
  EXPECT_FALSE(filled.IsPresent(cuts_[1].first, cuts_[1].marker));  // the other marker was not asked for
}

TEST_F(FillCli, BadOptionsAndOutputsAreRefusedByName) {
  const std::string in = Input().string(), out = (dir_ / "out.c3d").string();
  ExpectRefused({"fill", in, in}, "OUT");
  ExpectRefused({"fill", in, out, "--max-gap", "-1"}, "--max-gap");
  ExpectRefused({"fill", in, out, "--max-gap", "soon"}, "--max-gap");
  ExpectRefused({"fill", in, out, "--method", "magic"}, "--method");
  ExpectRefused({"fill", in, out, "--markers", "NoSuchMarker"}, "--markers");
  ExpectRefused({"fill", in, out, "--pca-variance", "2"}, "--pca-variance");
  ExpectRefused({"fill", in, out, "--pchip-max-gap", "3", "--max-gap", "1"}, "--max-gap");
  ExpectRefused({"fill", in, (dir_ / "out.wav").string()}, "extension");
  EXPECT_FALSE(fs::exists(out));
  ASSERT_EQ(RunFacecap({"fill", in, out, "--quiet"}).exit_code, 0);
  ExpectRefused({"fill", in, out}, "--force");
  EXPECT_EQ(RunFacecap({"fill", in, out, "--quiet", "--force"}).exit_code, 0);
  // prep has the same flags, checked before any work.
  ExpectRefused({"prep", (root_->path() / "session").string(), "--max-gap", "-1"}, "--max-gap");
  ExpectRefused({"prep", (root_->path() / "session").string(), "--method", "magic"}, "--method");
}

TEST_F(FillCli, FillsAMotiveCsvExport) {
  // A Motive export of three markers on one rigid body, the middle one missing for 0.25 s.
  std::string text =
      "Format Version,1.23,Take Name,Take 1,Capture Frame Rate,100.000000,Export Frame Rate,100.000000,"
      "Rotation Type,Quaternion,Length Units,Meters,Coordinate Space,Global\n\n"
      ",Type,Marker,Marker,Marker,Marker,Marker,Marker,Marker,Marker,Marker,Marker,Marker,Marker\n"
      ",Name,A,A,A,B,B,B,C,C,C,D,D,D\n,ID,1,1,1,2,2,2,3,3,3,4,4,4\n"
      ",,Position,Position,Position,Position,Position,Position,Position,Position,Position,Position,Position,Position\n"
      "Frame,Time (Seconds),X,Y,Z,X,Y,Z,X,Y,Z,X,Y,Z\n";
  for (int f = 0; f < 300; ++f) {
    const double t = f / 100.0, a = 0.3 * std::sin(1.3 * t), b = 0.2 * std::cos(0.7 * t);
    text += std::to_string(f) + "," + std::to_string(t);
    const double offsets[4][3] = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0, 0, 0.1}};
    for (int m = 0; m < 4; ++m) {
      const bool gap = m == 1 && f >= 100 && f < 125;
      for (int c = 0; c < 3; ++c) {
        const double v = (c == 0 ? a : c == 1 ? b : 1.0) + offsets[m][c];
        text += "," + (gap ? std::string() : std::to_string(v));
      }
    }
    text += "\n";
  }
  const fs::path in = dir_ / "take.csv", out = dir_ / "take.c3d", report = dir_ / "r.json";
  WriteText(in, text);
  const BoundedRun run = RunFacecap({"fill", in.string(), out.string(), "--report", report.string()});
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const core::Take filled = io::ReadC3d(out);
  ASSERT_EQ(filled.FindMarker("B"), 1);
  for (int f = 100; f < 125; ++f) {
    ASSERT_TRUE(filled.IsPresent(f, 1)) << f;
    const double t = f / 100.0;
    EXPECT_NEAR(filled.Position(f, 1).x(), 1000 * (0.3 * std::sin(1.3 * t) + 0.1), 0.5) << f;
  }
}

}  // namespace
}  // namespace facecap::test
