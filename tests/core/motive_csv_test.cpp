// Motive (OptiTrack) CSV export reading: a file in Motive's documented layout written here (rigid
// body, its solved markers, labelled and unlabelled markers, metres and millimetres, empty cells),
// detection through the registry, and the errors a user meets.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/motive_csv.h"
#include "core/io/registry.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

// A Motive 1.23 export: one rigid body "Head" (rotation as quaternion, position, mean marker
// error), one of its solved markers, two labelled markers and an unlabelled one.
std::string MotiveExport(const std::string& units, const std::string& rows) {
  return "Format Version,1.23,Take Name,Session 2024-05-02 Take 3,Take Notes,,Capture Frame Rate,120.000000,"
         "Export Frame Rate,120.000000,Capture Start Time,2024-05-02 10.15.02.117 AM,Capture Start Frame,0,"
         "Total Frames in Take,3,Total Exported Frames,3,Rotation Type,Quaternion,Length Units," +
         units + ",Coordinate Space,Global\r\n"
         "\r\n"
         ",Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,"
         "Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Marker,Marker,Marker,Marker,"
         "Marker,Marker,Marker,Marker,Marker,Marker,Marker\r\n"
         ",Name,Head,Head,Head,Head,Head,Head,Head,Head,Head:Marker1,Head:Marker1,Head:Marker1,Head:Marker1,"
         "Head:Marker1,Head:Marker1,Head:Marker1,Head:Marker1,LipUpper,LipUpper,LipUpper,LipUpper,"
         "Unlabeled 1021,Unlabeled 1021,Unlabeled 1021\r\n"
         ",ID,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,2,2,2,2,1021,1021,1021\r\n"
         ",,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,Position,Position,"
         "Position,Marker Quality,Position,Position,Position,Marker Quality,Position,Position,Position,"
         "Marker Quality,Position,Position,Position\r\n"
         "Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,,X,Y,Z,,X,Y,Z,,X,Y,Z,,X,Y,Z\r\n" +
         rows;
}

const char* kRows =
    "0,0.000000,0.01,0.02,0.03,0.99,0.100000,1.500000,0.200000,0.0002,0.110000,1.510000,0.210000,1,"
    "0.110100,1.510200,0.210300,0.98,0.050000,1.400000,0.250000,1,0.3,0.2,0.1\r\n"
    "1,0.008333,0.01,0.02,0.03,0.99,0.100000,1.500000,0.200000,0.0002,0.110000,1.510000,0.210000,1,"
    ",,,,0.051000,1.401000,0.251000,1,,,\r\n"
    "2,0.016667,0.01,0.02,0.03,0.99,0.100000,1.500000,0.200000,0.0002,0.110000,1.510000,0.210000,1,"
    "0.110300,1.510400,0.210500,0.97,0.052000,1.402000,0.252000,1,0.31,0.21,0.11\r\n";

TEST(MotiveCsv, ReadsMarkersInMillimetresWithMissingCells) {
  const core::Take take = ParseMotiveCsv(MotiveExport("Meters", kRows), "take3.csv");
  ASSERT_EQ(take.marker_count(), 4);
  EXPECT_EQ(take.marker_names[0], "Head:Marker1 (solved)");
  EXPECT_EQ(take.marker_names[1], "Head:Marker1");
  EXPECT_EQ(take.marker_names[2], "LipUpper");
  EXPECT_EQ(take.marker_names[3], "Unlabeled 1021");
  EXPECT_EQ(take.frame_count(), 3);
  EXPECT_DOUBLE_EQ(take.rate_hz, 120.0);
  EXPECT_EQ(take.first_frame, 1);
  EXPECT_NEAR(take.Position(0, 1).x(), 110.1f, 1e-3);
  EXPECT_NEAR(take.Position(0, 1).y(), 1510.2f, 1e-3);
  EXPECT_NEAR(take.Position(2, 2).z(), 252.0f, 1e-3);
  EXPECT_NEAR(take.Position(0, 0).x(), 110.0f, 1e-3);
  // Empty cells: missing, no flags.
  EXPECT_FALSE(take.IsPresent(1, 1));
  EXPECT_FALSE(take.IsPresent(1, 3));
  EXPECT_EQ(take.flags(1, 1), 0);
  EXPECT_EQ(take.flags(0, 1), core::kMeasured);
  EXPECT_EQ(take.metadata.at("motive.Take Name"), "Session 2024-05-02 Take 3");
  EXPECT_EQ(take.metadata.at("motive.rigid_bodies"), "Head");
  EXPECT_EQ(take.metadata.at("units"), "Meters");
}

TEST(MotiveCsv, MillimetresAndTheExportRate) {
  std::string text = MotiveExport("Millimeters", kRows);
  text.replace(text.find("Export Frame Rate,120.000000"), 28, "Export Frame Rate,60.000000");
  const core::Take take = ParseMotiveCsv(text, "mm.csv");
  EXPECT_DOUBLE_EQ(take.rate_hz, 60.0);
  EXPECT_NEAR(take.Position(0, 2).y(), 1.4f, 1e-6);
}

TEST(MotiveCsv, TheRegistryDetectsItAndRefusesToWriteIt) {
  test::TempDir dir;
  const auto path = dir / "take.dat";  // detected by content, not by name
  test::WriteText(path, MotiveExport("Meters", kRows));
  EXPECT_EQ(DetectFormat(path).id, "motive-csv");
  const core::Take take = ReadTake(path);
  EXPECT_EQ(take.marker_count(), 4);
  try {
    WriteTake(take, dir / "out.csv");
    ADD_FAILURE() << "Motive CSV was written";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("read only"), std::string::npos) << error.what();
  }
}

// Throws a FormatError at `line` whose message holds `needle`.
void ExpectError(const std::string& text, std::uint64_t line, const std::string& needle) {
  try {
    ParseMotiveCsv(text, "bad.csv");
    ADD_FAILURE() << "no error for " << needle;
  } catch (const FormatError& error) {
    ASSERT_TRUE(error.position().line.has_value()) << error.what();
    EXPECT_EQ(*error.position().line, line) << error.what();
    EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find("bad.csv"), std::string::npos) << error.what();
  }
}

TEST(MotiveCsv, ErrorsNameTheLineAndWhatWasExpected) {
  ExpectError("Frame,Time\n", 1, "Format Version");
  ExpectError(MotiveExport("Furlongs", kRows), 1, "Length Units");
  std::string no_rate = MotiveExport("Meters", kRows);
  no_rate.replace(no_rate.find("Export Frame Rate,120.000000"), 28, "Export Frame Rate,fast");
  ExpectError(no_rate, 1, "Export Frame Rate");
  // A row cut short (a truncated file): line 8 is the first data row.
  ExpectError(MotiveExport("Meters", "0,0.0,0.01,0.02\r\n"), 8, "cells");
  ExpectError(MotiveExport("Meters", std::string(kRows).replace(0, 1, "x")), 8, "frame number");
  std::string bad_value = kRows;
  bad_value.replace(bad_value.find("0.050000"), 8, "0.05x");
  ExpectError(MotiveExport("Meters", bad_value), 8, "LipUpper in column 19");
  // The header rows stop before the Frame row.
  ExpectError("Format Version,1.23,Capture Frame Rate,120\n\n,Type,Marker\n", 3, "Frame,Time");
}

TEST(MotiveCsv, ATruncatedHeaderIsAnErrorNotACrash) {
  const std::string text = MotiveExport("Meters", kRows);
  for (std::size_t cut = 0; cut < text.find("Frame,Time"); cut += 7) {
    try {
      ParseMotiveCsv(text.substr(0, cut), "cut.csv");
      ADD_FAILURE() << "accepted a header cut at " << cut;
    } catch (const FormatError&) {
    }
  }
}

// Found by libFuzzer: rows ended by a lone CR after an LF-ended one. The rows are counted on LF
// only for sizing, so the take must grow rather than be written past its end.
TEST(MotiveCsv, MixedLineEndingsReadEveryRow) {
  std::string rows;
  for (int f = 0; f < 40; ++f)
    rows += std::to_string(f) + ",0.0,0.01,0.02,0.03,0.99,0.1,1.5,0.2,0.0002,0.11,1.51,0.21,1,0.11,1.51,0.21,0.98,0.05,1.4," +
            std::to_string(0.25 + 0.001 * f) + ",1,0.3,0.2,0.1" + (f % 2 == 0 ? "\n" : "\r");
  const core::Take take = ParseMotiveCsv(MotiveExport("Meters", rows), "mixed.csv");
  ASSERT_EQ(take.frame_count(), 40);
  const int lip = take.FindMarker("LipUpper");
  ASSERT_GE(lip, 0);
  for (int f = 0; f < 40; ++f) EXPECT_NEAR(take.Position(f, lip).z(), 1000.0 * (0.25 + 0.001 * f), 1e-3) << f;
}

}  // namespace
}  // namespace facecap::io
