// Shared file and text helpers: atomic writes, line reading with every line ending, splitting,
// locale-independent number parsing and shortest round-trip formatting.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

TEST(FileUtil, AtomicWriteReplacesAndReadsBack) {
  test::TempDir dir;
  const auto path = dir / "out.bin";
  std::string bytes(100000, '\0');
  auto rng = test::Rng(2);
  for (char& c : bytes) c = static_cast<char>(rng() & 0xff);
  WriteFileAtomically(path, "old");
  WriteFileAtomically(path, bytes);
  EXPECT_EQ(ReadFileBytes(path), bytes);
  EXPECT_EQ(ReadFileHead(path, 10), bytes.substr(0, 10));
  EXPECT_EQ(ReadFileHead(path, 1 << 20).size(), bytes.size());
  // No temporary file is left beside the target.
  int entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    (void)entry;
    ++entries;
  }
  EXPECT_EQ(entries, 1);
}

// A writer in pieces starts the disk write of each kWritebackBytes as it goes, and the file it
// commits holds every piece in order, across the points where a writeback started.
TEST(FileUtil, ChunkedWriterStartsWritebackAsItGoesAndKeepsEveryByte) {
  test::TempDir dir;
  const auto path = dir / "big.bin";
  constexpr std::uint64_t kStep = AtomicFileWriter::kWritebackBytes;
  std::string expected;
  AtomicFileWriter writer(path);
  auto rng = test::Rng(5);
  // Nine pieces of 1.5 MiB, then 7 bytes: writebacks start after the 3rd, 6th and 9th piece (at
  // 4.5, 9 and 13.5 MiB), and the 7 bytes wait for the commit.
  for (int piece = 0; piece < 10; ++piece) {
    std::string bytes(piece == 9 ? 7 : (3 << 19), '\0');
    for (char& c : bytes) c = static_cast<char>(rng() & 0xff);
    writer.Write(bytes);
    expected += bytes;
    EXPECT_EQ(writer.written_bytes(), expected.size());
    EXPECT_LT(writer.written_bytes() - writer.writeback_started_bytes(), kStep) << "after piece " << piece;
  }
  EXPECT_EQ(writer.writeback_started_bytes(), std::uint64_t{3 << 19} * 9);
  EXPECT_FALSE(std::filesystem::exists(path));  // not in place before the commit
  writer.Commit();
  EXPECT_EQ(ReadFileBytes(path), expected);
}

TEST(FileUtil, ErrorsNameTheFile) {
  test::TempDir dir;
  try {
    ReadFileBytes(dir / "absent.c3d");
    FAIL();
  } catch (const IoError& error) {
    EXPECT_NE(std::string(error.what()).find("absent.c3d"), std::string::npos);
  }
  // Writing into a folder that does not exist fails cleanly and creates nothing.
  EXPECT_THROW(WriteFileAtomically(dir / "no" / "such" / "dir.txt", "x"), IoError);
  EXPECT_THROW(ReadFileBytes(dir.path()), IoError);  // a folder is not a file
}

TEST(LineReader, AcceptsLfCrlfCrAndCountsLines) {
  LineReader reader("a\nbb\r\nccc\rd");
  std::string_view line;
  std::vector<std::string> lines;
  std::vector<std::uint64_t> numbers;
  std::vector<std::size_t> offsets;
  while (reader.Next(line)) {
    lines.emplace_back(line);
    numbers.push_back(reader.line_number());
    offsets.push_back(reader.line_offset());
  }
  EXPECT_EQ(lines, (std::vector<std::string>{"a", "bb", "ccc", "d"}));
  EXPECT_EQ(numbers, (std::vector<std::uint64_t>{1, 2, 3, 4}));
  EXPECT_EQ(offsets, (std::vector<std::size_t>{0, 2, 6, 10}));
  EXPECT_TRUE(reader.at_end());

  LineReader empty_lines("\n\n");
  int count = 0;
  while (empty_lines.Next(line)) {
    EXPECT_TRUE(line.empty());
    ++count;
  }
  EXPECT_EQ(count, 2);
}

TEST(TextHelpers, SplitTrimCompare) {
  std::vector<std::string_view> fields;
  SplitInto("a\t\tb\t", '\t', fields);
  EXPECT_EQ(fields, (std::vector<std::string_view>{"a", "", "b", ""}));
  SplitWhitespaceInto("  x \t y  z ", fields);
  EXPECT_EQ(fields, (std::vector<std::string_view>{"x", "y", "z"}));
  EXPECT_EQ(Trim(" \t hi \r\n"), "hi");
  EXPECT_TRUE(StartsWith("FILE_VERSION\t2", "FILE_"));
  EXPECT_FALSE(StartsWith("FI", "FILE_"));
  EXPECT_TRUE(EqualsIgnoreCase("IntervalTier", "intervaltier"));
  EXPECT_FALSE(EqualsIgnoreCase("Interval", "IntervalTier"));
  EXPECT_EQ(StripUtf8Bom("\xEF\xBB\xBFtext"), "text");
  EXPECT_EQ(StripUtf8Bom("text"), "text");
}

TEST(Numbers, ParseWholeFieldsOnly) {
  double d = 0;
  float f = 0;
  std::int64_t i = 0;
  EXPECT_TRUE(ParseDouble(" 250.833 ", d));
  EXPECT_EQ(d, 250.833);
  EXPECT_TRUE(ParseDouble("-1e-3", d));
  EXPECT_EQ(d, -0.001);
  EXPECT_FALSE(ParseDouble("1,5", d));  // decimal comma is not a number here
  EXPECT_FALSE(ParseDouble("12abc", d));
  EXPECT_FALSE(ParseDouble("", d));
  EXPECT_TRUE(ParseFloat("36.167", f));
  EXPECT_EQ(f, 36.167f);
  EXPECT_TRUE(ParseInt64("-705", i));
  EXPECT_EQ(i, -705);
  EXPECT_FALSE(ParseInt64("7.5", i));
  EXPECT_FALSE(ParseInt64("99999999999999999999", i));
}

TEST(Numbers, FormattingIsShortestAndRoundTrips) {
  EXPECT_EQ(FormatDouble(0.1), "0.1");
  EXPECT_EQ(FormatDouble(2.0), "2");
  EXPECT_EQ(FormatFloat(36.167f), "36.167");
  auto rng = test::Rng(3);
  std::uniform_real_distribution<double> value(-1e6, 1e6);
  for (int k = 0; k < 10000; ++k) {
    const double x = value(rng);
    double back = 0;
    ASSERT_TRUE(ParseDouble(FormatDouble(x), back));
    ASSERT_EQ(back, x);
    const float xf = static_cast<float>(x);
    float back_f = 0;
    ASSERT_TRUE(ParseFloat(FormatFloat(xf), back_f));
    ASSERT_EQ(back_f, xf);
  }
}

}  // namespace
}  // namespace facecap::io
