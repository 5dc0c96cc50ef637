// MPEG-4 building blocks: the FAP table, FAPU, the shipped 29-marker layout and the linear
// marker → FAP map with its inverse.
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "core/data_dir.h"
#include "core/error.h"
#include "core/marker_layout.h"
#include "core/mpeg4/fap_map.h"
#include "core/mpeg4/fap_table.h"
#include "core/mpeg4/fapu.h"
#include "tests/test_support.h"

namespace facecap::core {
namespace {

const Eigen::Vector3d kDown(0, -1, 0), kUp(0, 1, 0), kLeft(1, 0, 0), kRight(-1, 0, 0), kForward(0, 0, 1);

MarkerLayout Paper29() { return MarkerLayout::Load(DataFile("layouts/paper29.json")); }

TEST(FapTable, HasTheThirtyEightMarkerFapsInOrder) {
  std::vector<int> expected;
  for (int id = 3; id <= 18; ++id) expected.push_back(id);
  for (int id = 31; id <= 42; ++id) expected.push_back(id);
  for (int id = 51; id <= 60; ++id) expected.push_back(id);
  EXPECT_EQ(MarkerFapIds(), expected);
  ASSERT_EQ(MarkerFaps().size(), 38u);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(MarkerFapIndex(expected[i]), static_cast<int>(i));
    EXPECT_DOUBLE_EQ(MarkerFaps()[i].direction.norm(), 1.0) << "FAP " << expected[i];
  }
  EXPECT_EQ(MarkerFapIndex(19), -1);
  EXPECT_EQ(MarkerFapIndex(1), -1);
}

TEST(FapTable, RowsMatchTheStandard) {
  struct Expected {
    int id;
    const char* name;
    FapUnit unit;
    Eigen::Vector3d direction;
    const char* feature_point;
    bool unidirectional;
  };
  const Expected rows[] = {
      {3, "open_jaw", FapUnit::kMNS, kDown, "2.1", true},
      {6, "stretch_l_cornerlip", FapUnit::kMW, kLeft, "2.4", false},
      {7, "stretch_r_cornerlip", FapUnit::kMW, kRight, "2.5", false},
      {14, "thrust_jaw", FapUnit::kMNS, kForward, "2.1", true},
      {15, "shift_jaw", FapUnit::kMW, kRight, "2.1", false},
      {18, "depress_chin", FapUnit::kMNS, kUp, "2.10", false},
      {33, "raise_l_m_eyebrow", FapUnit::kENS, kUp, "4.3", false},
      {37, "squeeze_l_eyebrow", FapUnit::kES, kRight, "4.1", false},
      {38, "squeeze_r_eyebrow", FapUnit::kES, kLeft, "4.2", false},
      {39, "puff_l_cheek", FapUnit::kES, kLeft, "5.1", false},
      {42, "lift_r_cheek", FapUnit::kENS, kUp, "5.4", true},
      {51, "lower_t_midlip_o", FapUnit::kMNS, kDown, "8.1", false},
      {54, "stretch_r_cornerlip_o", FapUnit::kMW, kRight, "8.4", false},
      {58, "raise_b_lip_rm_o", FapUnit::kMNS, kUp, "8.8", false},
      {60, "raise_r_cornerlip_o", FapUnit::kMNS, kUp, "8.4", false},
  };
  for (const auto& row : rows) {
    const FapDefinition* fap = FindFap(row.id);
    ASSERT_NE(fap, nullptr) << row.id;
    EXPECT_EQ(fap->id, row.id);
    EXPECT_EQ(fap->name, row.name);
    EXPECT_EQ(fap->unit, row.unit) << row.id;
    EXPECT_EQ(fap->direction, row.direction) << row.id;
    EXPECT_EQ(fap->feature_point, row.feature_point) << row.id;
    EXPECT_EQ(fap->unidirectional, row.unidirectional) << row.id;
  }
  // Only open_jaw, thrust_jaw and the cheek lifts are unidirectional in the subset.
  std::set<int> unidirectional;
  for (const auto& fap : MarkerFaps())
    if (fap.unidirectional) unidirectional.insert(fap.id);
  EXPECT_EQ(unidirectional, (std::set<int>{3, 14, 41, 42}));
}

TEST(FapTable, CoversTheOtherIdsAndRejectsCompoundOnes) {
  EXPECT_EQ(FindFap(1), nullptr);
  EXPECT_EQ(FindFap(2), nullptr);
  EXPECT_EQ(FindFap(69), nullptr);
  for (int id = 3; id <= 68; ++id) ASSERT_NE(FindFap(id), nullptr) << id;
  EXPECT_EQ(FindFap(19)->unit, FapUnit::kIRISD);
  EXPECT_EQ(FindFap(48)->unit, FapUnit::kAU);
  EXPECT_EQ(FindFap(48)->direction, Eigen::Vector3d::Zero());
  EXPECT_STREQ(ToString(FapUnit::kENS), "ENS");
}

TEST(Layout, Paper29HasFourReferenceAndTwentyFiveFacialMarkers) {
  const MarkerLayout layout = Paper29();
  EXPECT_EQ(layout.name, "paper29");
  EXPECT_EQ(layout.size(), 29);
  EXPECT_EQ(layout.IndicesWithRole(MarkerRole::kReference).size(), 4u);
  EXPECT_EQ(layout.IndicesWithRole(MarkerRole::kFacial).size(), 25u);
  std::set<std::string> points;
  for (const auto& marker : layout.markers) {
    ASSERT_TRUE(marker.neutral_mm.has_value()) << marker.name;
    if (marker.role == MarkerRole::kFacial) {
      EXPECT_FALSE(marker.feature_point.empty()) << marker.name;
      EXPECT_TRUE(points.insert(marker.feature_point).second) << "duplicate " << marker.feature_point;
    }
    // Left-side markers have x > 0 in the MPEG-4 head frame, right-side ones x < 0.
    if (marker.name.find("Left") != std::string::npos) {
      EXPECT_GT(marker.neutral_mm->x(), 0.0) << marker.name;
    }
    if (marker.name.find("Right") != std::string::npos) {
      EXPECT_LT(marker.neutral_mm->x(), 0.0) << marker.name;
    }
  }
  for (const char* point : {"8.1", "8.2", "8.3", "8.4", "8.5", "8.6", "8.7", "8.8", "2.1", "2.10", "4.1", "4.2",
                            "4.3", "4.4", "4.5", "4.6", "5.1", "5.2", "5.3", "5.4", "9.1", "9.2", "9.3"})
    EXPECT_GE(layout.FindFeaturePoint(point), 0) << point;
  // Geometry: mouth ≈ 50 mm wide, ears ≈ 150 mm apart, nose tip in front of everything.
  const auto at = [&](const char* name) { return *layout.markers[static_cast<std::size_t>(layout.Find(name))].neutral_mm; };
  EXPECT_NEAR((at("LeftEar") - at("RightEar")).norm(), 150.0, 10.0);
  EXPECT_NEAR(at("LipCornerLeft").x() - at("LipCornerRight").x(), 50.0, 5.0);
  for (const auto& marker : layout.markers) EXPECT_LE(marker.neutral_mm->z(), at("NoseTip").z()) << marker.name;
  EXPECT_GT(at("UpperLipMid").y(), at("LowerLipMid").y());
  EXPECT_GT(at("BrowMidLeft").y(), at("NostrilLeft").y());
}

TEST(Fapu, EstimatedFromPaper29IsPlausibleAndMatchesTheShippedValues) {
  const MarkerLayout layout = Paper29();
  const Fapu fapu = EstimateFapu(layout);
  const auto x = [&](const char* point) {
    return layout.markers[static_cast<std::size_t>(layout.FindFeaturePoint(point))].neutral_mm->x();
  };
  EXPECT_EQ(fapu.UnitMm(FapUnit::kMW), (x("8.3") - x("8.4")) / 1024.0);
  EXPECT_GT(fapu.es0, 55.0);
  EXPECT_LT(fapu.es0, 72.0);
  EXPECT_GT(fapu.ens0, 25.0);
  EXPECT_LT(fapu.ens0, 50.0);
  EXPECT_GT(fapu.mns0, 15.0);
  EXPECT_LT(fapu.mns0, 35.0);
  EXPECT_GT(fapu.irisd0, 9.0);
  EXPECT_LT(fapu.irisd0, 14.0);
  EXPECT_EQ(fapu.UnitMm(FapUnit::kAU), 1e-5);
  EXPECT_DOUBLE_EQ(fapu.UnitMm(FapUnit::kENS), fapu.ens0 / 1024.0);

  const auto stored = FapuFromLayoutFile(DataFile("layouts/paper29.json"));
  ASSERT_TRUE(stored.has_value());
  EXPECT_NEAR(stored->irisd0, fapu.irisd0, 1e-9);
  EXPECT_NEAR(stored->es0, fapu.es0, 1e-9);
  EXPECT_NEAR(stored->ens0, fapu.ens0, 1e-9);
  EXPECT_NEAR(stored->mns0, fapu.mns0, 1e-9);
  EXPECT_NEAR(stored->mw0, fapu.mw0, 1e-9);
  EXPECT_NEAR(FapuForLayoutFile(DataFile("layouts/paper29.json")).mw0, fapu.mw0, 1e-9);
  // FapuToJson writes what FapuFromLayoutJson reads.
  const auto round = FapuFromLayoutJson("{\"markers\": [], \"fapu\": " + FapuToJson(fapu) + "}", "mem");
  ASSERT_TRUE(round.has_value());
  EXPECT_EQ(round->ens0, fapu.ens0);
}

TEST(Fapu, EstimationNamesTheMissingFeaturePoint) {
  MarkerLayout layout = Paper29();
  layout.markers.erase(layout.markers.begin() + layout.FindFeaturePoint("9.2"));
  try {
    EstimateFapu(layout);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("9.2"), std::string::npos) << error.what();
  }
  MarkerLayout no_neutral = Paper29();
  no_neutral.markers[static_cast<std::size_t>(no_neutral.FindFeaturePoint("4.5"))].neutral_mm.reset();
  EXPECT_THROW(EstimateFapu(no_neutral), Error);
}

TEST(Fapu, LayoutFileFapuIsOptionalAndValidated) {
  EXPECT_FALSE(FapuFromLayoutJson(R"({"markers": []})", "a.json").has_value());
  try {
    FapuFromLayoutJson(R"({"fapu": {"irisd0_mm": 11, "es0_mm": 64, "ens0_mm": 38, "mns0_mm": -1, "mw0_mm": 50}})",
                       "a.json");
    FAIL() << "expected an error";
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("a.json"), std::string::npos);
    EXPECT_NE(std::string(error.what()).find("mns0_mm"), std::string::npos) << error.what();
  }
  EXPECT_THROW(FapuFromLayoutJson(R"({"fapu": {"es0_mm": 64}})", "a.json"), FormatError);
  Fapu bad{11, 64, 38, 24, 0};
  try {
    bad.Check();
    FAIL() << "expected an error";
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("mw0"), std::string::npos) << error.what();
  }
}

class FapMapTest : public ::testing::Test {
 protected:
  void SetUp() override {
    layout = Paper29();
    fapu = EstimateFapu(layout);
    map = FapMap::Load(DataFile("fap_maps/paper29.json"), layout, fapu);
  }
  int Column(const std::string& marker, int axis) const {
    for (int i = 0; i < map.marker_count(); ++i)
      if (map.marker_names()[static_cast<std::size_t>(i)] == marker) return 3 * i + axis;
    ADD_FAILURE() << "no marker " << marker;
    return 0;
  }
  double Fap(const Eigen::VectorXd& faps, int id) const { return faps[MarkerFapIndex(id)]; }

  MarkerLayout layout;
  Fapu fapu;
  FapMap map;
};

TEST_F(FapMapTest, ShippedMapHasTheFacialMarkersInLayoutOrder) {
  EXPECT_EQ(map.fap_ids(), MarkerFapIds());
  ASSERT_EQ(map.marker_count(), 25);
  EXPECT_EQ(map.m().rows(), 38);
  EXPECT_EQ(map.m().cols(), 75);
  EXPECT_EQ(map.marker_names().front(), "UpperLipMid");
  EXPECT_EQ(map.x0().segment<3>(Column("Chin", 0)), Eigen::Vector3d(0, -84, 66));
  EXPECT_EQ(map.f0(), Eigen::VectorXd::Zero(38));
  // Inner-lip rows repeat outer-lip rows (no inner-lip markers): 10 dependent rows.
  EXPECT_EQ(map.rank(), 28);
}

TEST_F(FapMapTest, NeutralGivesZeroFaps) {
  const Eigen::VectorXd faps = map.ToFaps(map.x0());
  EXPECT_EQ(faps, Eigen::VectorXd::Zero(38));
}

TEST_F(FapMapTest, ChinDownOpensTheJaw) {
  const double d = 7.25;
  Eigen::VectorXd x = map.x0();
  x[Column("Chin", 1)] -= d;
  const Eigen::VectorXd faps = map.ToFaps(x);
  EXPECT_DOUBLE_EQ(Fap(faps, 3), d / fapu.UnitMm(FapUnit::kMNS));
  EXPECT_DOUBLE_EQ(Fap(faps, 3), d * 1024.0 / fapu.mns0);
  // depress_chin is relative to the jaw: the chin boss stayed, so relative to the jaw it rose.
  EXPECT_DOUBLE_EQ(Fap(faps, 18), d / fapu.UnitMm(FapUnit::kMNS));
  // Lower-lip FAPs are relative to the jaw too: a lip that stays while the jaw drops is raised.
  EXPECT_DOUBLE_EQ(Fap(faps, 52), d / fapu.UnitMm(FapUnit::kMNS));
  EXPECT_EQ(Fap(faps, 51), 0.0);
  EXPECT_EQ(Fap(faps, 14), 0.0);
  // Lip and jaw moving down together: jaw open, lower lip unchanged relative to it.
  x[Column("LowerLipMid", 1)] -= d;
  x[Column("ChinBoss", 1)] -= d;
  const Eigen::VectorXd together = map.ToFaps(x);
  EXPECT_DOUBLE_EQ(Fap(together, 3), d / fapu.UnitMm(FapUnit::kMNS));
  EXPECT_EQ(Fap(together, 52), 0.0);
  EXPECT_EQ(Fap(together, 18), 0.0);
}

TEST_F(FapMapTest, DirectionsFollowTheTable) {
  const double d = 2.0;
  struct Case {
    const char* marker;
    int axis;
    double delta;
    int fap;
  };
  const Case cases[] = {
      {"LipCornerLeft", 0, +d, 53},  {"LipCornerRight", 0, -d, 54}, {"UpperLipMid", 1, -d, 51},
      {"BrowMidLeft", 1, +d, 33},    {"BrowInnerLeft", 0, -d, 37},  {"BrowInnerRight", 0, +d, 38},
      {"CheekRight", 0, -d, 40},     {"CheekboneLeft", 1, +d, 41},  {"Chin", 2, +d, 14},
      {"Chin", 0, -d, 15},           {"LowerLipMid", 2, +d, 16},    {"LipCornerRight", 1, +d, 60},
  };
  for (const auto& c : cases) {
    Eigen::VectorXd x = map.x0();
    x[Column(c.marker, c.axis)] += c.delta;
    const Eigen::VectorXd faps = map.ToFaps(x);
    const double unit = fapu.UnitMm(FindFap(c.fap)->unit);
    EXPECT_DOUBLE_EQ(Fap(faps, c.fap), d / unit) << c.marker << " → FAP " << c.fap;
    // Moving one marker component along a FAP's direction moves it along that direction.
    EXPECT_GT(Fap(faps, c.fap), 0.0);
  }
}

TEST_F(FapMapTest, MissingMarkersSpoilOnlyTheirFaps) {
  Eigen::MatrixXd frames(2, 75);
  frames.row(0) = map.x0().transpose();
  frames.row(1) = map.x0().transpose();
  frames(1, Column("NoseTip", 0)) = std::nan("");  // no FAP uses the nose
  frames(1, Column("BrowOuterLeft", 1)) = std::nan("");
  const Eigen::MatrixXd faps = map.ToFapFrames(frames);
  ASSERT_EQ(faps.rows(), 2);
  EXPECT_TRUE(faps.row(0).allFinite());
  for (int r = 0; r < 38; ++r) {
    if (map.fap_ids()[static_cast<std::size_t>(r)] == 35) {
      EXPECT_TRUE(std::isnan(faps(1, r)));
    } else {
      EXPECT_EQ(faps(1, r), 0.0) << "FAP " << map.fap_ids()[static_cast<std::size_t>(r)];
    }
  }
}

TEST_F(FapMapTest, InverseReproducesWhatTheMapSees) {
  auto rng = test::Rng(1);
  std::normal_distribution<double> noise(0.0, 3.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd x = map.x0();
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += noise(rng);
    const Eigen::VectorXd f = map.ToFaps(x);
    const Eigen::VectorXd back = map.ToMarkers(f);
    // The displacement components M sees come back exactly …
    EXPECT_LT((map.m() * (back - map.x0()) - map.m() * (x - map.x0())).cwiseAbs().maxCoeff(), 1e-9);
    // … so every FAP vector computed from markers survives the round trip.
    EXPECT_LT((map.ToFaps(back) - f).cwiseAbs().maxCoeff(), 1e-9);
    // Markers no FAP uses stay neutral (minimum norm).
    EXPECT_NEAR(back[Column("NoseTip", 1)], map.x0()[Column("NoseTip", 1)], 1e-9);
  }
}

TEST_F(FapMapTest, ArbitraryFapsAreProjectedOntoReachableOnes) {
  auto rng = test::Rng(2);
  std::uniform_real_distribution<double> value(-300.0, 300.0);
  Eigen::VectorXd f(38);
  for (Eigen::Index i = 0; i < f.size(); ++i) f[i] = value(rng);
  const Eigen::VectorXd p = map.ProjectFaps(f);
  // A projection: idempotent, and the residual is orthogonal to every reachable FAP vector.
  EXPECT_LT((map.ProjectFaps(p) - p).cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::MatrixXd range = map.unit_mm().cwiseInverse().asDiagonal() * map.m();
  EXPECT_LT((range.transpose() * (f - p)).cwiseAbs().maxCoeff(), 1e-9);
  // Rows with their own marker component are reproduced exactly (open_jaw, brows, cheeks).
  for (int id : {3, 14, 15, 18, 31, 36, 37, 39, 42})
    EXPECT_NEAR(p[MarkerFapIndex(id)], f[MarkerFapIndex(id)], 1e-9) << "FAP " << id;
  // Duplicated inner/outer rows meet in the middle.
  EXPECT_NEAR(p[MarkerFapIndex(53)], 0.5 * (f[MarkerFapIndex(6)] + f[MarkerFapIndex(53)]), 1e-9);
  // Batch inverse agrees with the single-frame one.
  Eigen::MatrixXd frames(1, 38);
  frames.row(0) = f.transpose();
  EXPECT_LT((map.ToMarkerFrames(frames).row(0).transpose() - map.ToMarkers(f)).cwiseAbs().maxCoeff(), 1e-9);
  // The blockwise float version agrees with the double one over several blocks and a partial one.
  Eigen::MatrixXd many(5000, 38);
  for (Eigen::Index i = 0; i < many.size(); ++i) many.data()[i] = value(rng);
  core::PointMatrix floats;
  map.ToMarkerFrames(many, floats);
  const Eigen::MatrixXd doubles = map.ToMarkerFrames(many);
  ASSERT_EQ(floats.rows(), 5000);
  ASSERT_EQ(floats.cols(), doubles.cols());
  EXPECT_LT((floats.cast<double>() - doubles).cwiseAbs().maxCoeff(), 1e-4 * (1.0 + doubles.cwiseAbs().maxCoeff()));
  // FAPs given as a low-rank product (a PCA's scores · components + mean, 9000 frames: two full
  // blocks and a partial one) give the same markers as the FAPs themselves, and a wrong size is refused.
  Eigen::MatrixXd scores(9000, 4), components(4, 38);
  Eigen::VectorXd mean(38);
  for (Eigen::Index i = 0; i < scores.size(); ++i) scores.data()[i] = value(rng);
  for (Eigen::Index i = 0; i < components.size(); ++i) components.data()[i] = 0.3 * value(rng);
  for (Eigen::Index i = 0; i < mean.size(); ++i) mean[i] = value(rng);
  const Eigen::MatrixXd low_rank = (scores * components).rowwise() + mean.transpose();
  core::PointMatrix from_scores;
  map.ToMarkerFramesFromScores(scores, components, mean, from_scores);
  const Eigen::MatrixXd expected = map.ToMarkerFrames(low_rank);
  ASSERT_EQ(from_scores.rows(), 9000);
  ASSERT_EQ(from_scores.cols(), expected.cols());
  EXPECT_LT((from_scores.cast<double>() - expected).cwiseAbs().maxCoeff(), 1e-4 * (1.0 + expected.cwiseAbs().maxCoeff()));
  EXPECT_GT(expected.cwiseAbs().maxCoeff(), 1.0);  // the comparison is not between near-zeros
  EXPECT_THROW(map.ToMarkerFramesFromScores(scores, components.leftCols(37), mean, from_scores), Error);
  EXPECT_THROW(map.ToMarkerFramesFromScores(scores.leftCols(3), components, mean, from_scores), Error);
}

TEST_F(FapMapTest, JsonRoundTrip) {
  const FapMap again = FapMap::FromJson(map.ToJson(), "round.json", layout, fapu);
  EXPECT_EQ(again.m(), map.m());
  EXPECT_EQ(again.x0(), map.x0());
  EXPECT_EQ(again.marker_names(), map.marker_names());
  EXPECT_EQ(again.rank(), map.rank());
}

std::string ExpectFormatError(const std::string& text, const MarkerLayout& layout, const Fapu& fapu) {
  try {
    FapMap::FromJson(text, "bad_map.json", layout, fapu);
  } catch (const FormatError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no error for " << text;
  return {};
}

TEST_F(FapMapTest, BadFilesNameTheFileAndTheRow) {
  // Start from the shipped file and break one thing at a time.
  const std::string good = test::ReadText(DataFile("fap_maps/paper29.json"));
  auto replace = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return text.replace(at, from.size(), to);
  };
  struct Case {
    std::string text;
    std::string must_contain;
  };
  const Case cases[] = {
      {replace(R"("marker": "Chin", "axis": "y", "weight": -1.0)", R"("marker": "Chim", "axis": "y", "weight": -1.0)"),
       "rows[0] (FAP 3).terms[0].marker \"Chim\""},
      {replace(R"("marker": "Chin", "axis": "y", "weight": -1.0)", R"("marker": "LeftEar", "axis": "y", "weight": -1.0)"),
       "reference"},
      {replace(R"("marker": "Chin", "axis": "y", "weight": -1.0)", R"("marker": "Chin", "axis": "w", "weight": -1.0)"),
       "rows[0] (FAP 3).terms[0].axis"},
      {replace(R"("marker": "Chin", "axis": "y", "weight": -1.0)", R"("marker": "Chin", "axis": "y", "weight": "a")"),
       "rows[0] (FAP 3).terms[0].weight"},
      {replace(R"("fap": 3,)", R"("fap": 19,)"), "rows[0] (FAP 19)"},
      {replace(R"("fap": 3,)", R"("fap": 4,)"), "rows[1] (FAP 4)"},
      {replace(R"("fap": 60,)", R"("fap": 59,)"), "FAP 59"},
      {replace(R"("format": "facecap-fap-map")", R"("format": "other")"), "format"},
      {replace(R"("version": 1)", R"("version": 2)"), "version 2"},
      {"{\"format\": ", "valid JSON"},
  };
  for (const auto& c : cases) {
    const std::string message = ExpectFormatError(c.text, layout, fapu);
    EXPECT_NE(message.find("bad_map.json"), std::string::npos) << message;
    EXPECT_NE(message.find(c.must_contain), std::string::npos) << message;
  }
  // A row missing altogether is named.
  std::string missing = ExpectFormatError(
      R"({"format": "facecap-fap-map", "version": 1, "rows": [{"fap": 3, "terms": []}]})", layout, fapu);
  EXPECT_NE(missing.find("missing FAP 4, 5"), std::string::npos) << missing;
  // Non-finite weights cannot be written in JSON, but a huge literal overflows to inf.
  const std::string overflow = ExpectFormatError(
      replace(R"("marker": "Chin", "axis": "y", "weight": -1.0)", R"("marker": "Chin", "axis": "y", "weight": 1e999)"),
      layout, fapu);
  EXPECT_FALSE(overflow.empty());
  // A facial marker without a neutral position cannot give X0.
  MarkerLayout no_neutral = layout;
  no_neutral.markers[static_cast<std::size_t>(no_neutral.Find("NoseTip"))].neutral_mm.reset();
  EXPECT_NE(ExpectFormatError(good, no_neutral, fapu).find("NoseTip"), std::string::npos);
  EXPECT_THROW(FapMap::Load("/nonexistent/map.json", layout, fapu), IoError);
}

TEST_F(FapMapTest, ConstructorAndSettersCheckShapes) {
  EXPECT_THROW(FapMap({"a"}, Eigen::MatrixXd::Zero(38, 4), Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(38), fapu),
               Error);
  EXPECT_THROW(map.set_x0(Eigen::VectorXd::Zero(3)), Error);
  EXPECT_THROW(map.ToFaps(Eigen::VectorXd::Zero(3)), Error);
  EXPECT_THROW(map.ToMarkers(Eigen::VectorXd::Zero(37)), Error);
  // A neutral offset F0 shifts every FAP and is undone by the inverse.
  FapMap shifted = map;
  Eigen::VectorXd f0 = Eigen::VectorXd::Constant(38, 5.0);
  shifted.set_f0(f0);
  EXPECT_EQ(shifted.ToFaps(shifted.x0()), f0);
  EXPECT_LT((shifted.ToMarkers(f0) - shifted.x0()).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
}  // namespace facecap::core
