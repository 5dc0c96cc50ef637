// MPEG-4 ASCII .fap files: header and comments, mask lines, FAPs 1 and 2 with their extra tokens,
// round trips and clear errors.
#include <cmath>
#include <iterator>
#include <limits>
#include <random>

#include <sstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/fap_file.h"
#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

core::FapSequence RandomFaps(std::uint64_t salt, std::int64_t frames) {
  auto rng = test::Rng(salt);
  std::uniform_int_distribution<int> value(-800, 800);
  std::bernoulli_distribution sent(0.4);
  core::FapSequence faps(frames, 30.0);
  faps.name = "random";
  faps.comments = {"written by fap_file_test"};
  for (std::int64_t f = 0; f < frames; ++f) {
    for (int fap = 3; fap <= core::kFapCount; ++fap)
      if (sent(rng)) faps.Set(f, fap, value(rng));
    if (sent(rng)) {
      faps.mask(f, 0) = 1;
      faps.viseme[static_cast<size_t>(f)] = {3, 7, 40, 0};
    }
    if (sent(rng)) {
      faps.mask(f, 1) = 1;
      faps.expression[static_cast<size_t>(f)] = {2, 63, 5, 10, 0, 1};
    }
  }
  return faps;
}

TEST(FapFile, ParsesHeaderMaskAndCompoundFaps) {
  std::string mask(68 * 2 - 1, ' ');
  for (int i = 0; i < 68; ++i) mask[static_cast<size_t>(2 * i)] = (i == 0 || i == 2 || i == 67) ? '1' : '0';
  const std::string text = "# facecap test\n2.1 hello 25 2\n" + mask + "\n0 1 2 50 0 -120 33\n" + mask +
                           "\r\n1 4 5 0 1 17 -2\n";
  const core::FapSequence faps = ParseFap(text, "t.fap");
  EXPECT_EQ(faps.name, "hello");
  EXPECT_EQ(faps.fps, 25.0);
  ASSERT_EQ(faps.frame_count(), 2);
  EXPECT_EQ(faps.comments, std::vector<std::string>{"facecap test"});
  EXPECT_TRUE(faps.IsSent(0, 1));
  EXPECT_FALSE(faps.IsSent(0, 2));
  EXPECT_EQ(faps.viseme[0], (core::VisemeFap{1, 2, 50, 0}));
  EXPECT_EQ(faps.Value(0, 3), -120);
  EXPECT_EQ(faps.Value(0, 68), 33);
  EXPECT_EQ(faps.viseme[1], (core::VisemeFap{4, 5, 0, 1}));
  EXPECT_EQ(faps.Value(1, 3), 17);
  EXPECT_EQ(faps.Value(1, 68), -2);
}

TEST(FapFile, WritesTheStandardsTextExactly) {
  // Comments, the header, a mask line of 68 flags separated by spaces, then the frame number and
  // the masked FAPs in order (FAP 1 four tokens, FAP 2 six), values rounded to integers.
  core::FapSequence faps(2, 25.0);
  faps.name = "two words";
  faps.comments = {"by facecap"};
  faps.mask(0, 0) = 1;
  faps.viseme[0] = {1, 2, 50, 0};
  faps.Set(0, 3, -120.4);
  faps.Set(0, 68, 33);
  faps.mask(1, 1) = 1;
  faps.expression[1] = {2, 63, 5, 10, 0, 1};
  faps.Set(1, 4, 1e6 + 0.5);
  std::string mask0(68 * 2 - 1, '0'), mask1 = mask0;
  for (int i = 0; i < 67; ++i) mask0[static_cast<size_t>(2 * i + 1)] = mask1[static_cast<size_t>(2 * i + 1)] = ' ';
  mask0[0] = mask0[4] = mask0[2 * 67] = '1';
  mask1[2] = mask1[6] = '1';
  EXPECT_EQ(SerializeFap(faps), "# by facecap\n2.1 two_words 25 2\n" + mask0 + "\n0 1 2 50 0 -120 33\n" + mask1 +
                                    "\n1 2 63 5 10 0 1 1000001\n");
}

TEST(FapFile, AUniformStreamIsWrittenAsItsFapSequenceWouldBe) {
  auto rng = test::Rng(9);
  std::normal_distribution<double> value(0.0, 300.0);
  const std::vector<int> ids = {5, 3, 19, 68, 4};  // any order: the data line lists FAP order
  Eigen::MatrixXd values(40, static_cast<Eigen::Index>(ids.size()));
  for (Eigen::Index i = 0; i < values.size(); ++i) values.data()[i] = value(rng);
  core::FapSequence faps(values.rows(), 60.0);
  faps.name = "uniform stream";
  faps.comments = {"one", "two"};
  for (Eigen::Index f = 0; f < values.rows(); ++f)
    for (std::size_t k = 0; k < ids.size(); ++k) faps.Set(f, ids[k], values(f, static_cast<Eigen::Index>(k)));
  test::TempDir dir;
  WriteFap(UniformFapStream{faps.name, 60.0, faps.comments, ids, values}, dir / "u.fap");
  EXPECT_EQ(ReadFileBytes(dir / "u.fap"), SerializeFap(faps));
  // Formatted in blocks on the cores and written in order: a long stream (several rounds of
  // blocks and a partial one) equals its whole text too.
  Eigen::MatrixXd long_values(45000, 5);
  for (Eigen::Index i = 0; i < long_values.size(); ++i) long_values.data()[i] = value(rng);
  core::FapSequence long_faps(long_values.rows(), 60.0);
  for (Eigen::Index f = 0; f < long_values.rows(); ++f)
    for (std::size_t k = 0; k < ids.size(); ++k) long_faps.Set(f, ids[k], long_values(f, static_cast<Eigen::Index>(k)));
  WriteFap(UniformFapStream{"", 60.0, {}, ids, long_values}, dir / "long.fap");
  EXPECT_EQ(ReadFileBytes(dir / "long.fap"), SerializeFap(long_faps));
  // Bad values in two blocks: the error names the first, whichever thread met it first.
  long_values(41000, 0) = std::numeric_limits<double>::infinity();
  long_values(20000, 1) = std::nan("");
  try {
    WriteFap(UniformFapStream{"", 60.0, {}, ids, long_values}, dir / "long_bad.fap");
    ADD_FAILURE() << "a NaN was written";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("FAP 3 of frame 20000"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "long_bad.fap"));
  // A FAP twice, FAPs 1–2 (compound) or a column count that does not match are refused, nothing written.
  EXPECT_THROW(WriteFap(UniformFapStream{"x", 60.0, {}, {3, 3, 4, 5, 6}, values}, dir / "bad.fap"), Error);
  EXPECT_THROW(WriteFap(UniformFapStream{"x", 60.0, {}, {1, 3, 4, 5, 6}, values}, dir / "bad.fap"), Error);
  EXPECT_THROW(WriteFap(UniformFapStream{"x", 60.0, {}, {3, 4}, values}, dir / "bad.fap"), Error);
  values(7, 2) = std::nan("");
  EXPECT_THROW(WriteFap(UniformFapStream{"x", 60.0, {}, ids, values}, dir / "bad.fap"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.fap"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), std::filesystem::directory_iterator()), 2);  // u.fap, long.fap
}

TEST(FapFile, ValuesRoundAsLlroundDoes) {
  // Halves go away from zero; the doubles next to halves and to integers, and the ends of the
  // range, round as std::llround rounds them (the writer rounds inline, not through libm).
  std::vector<double> cases = {0.5, -0.5, 2.5, -2.5, 1e6 + 0.5, -(1e6 + 0.5), 2147483647.0, -2147483647.0, 0.0, -0.0};
  for (const double half : {0.5, 1.5, 7.5, 123456.5}) {
    cases.push_back(std::nextafter(half, 0.0));
    cases.push_back(-std::nextafter(half, 0.0));
    cases.push_back(std::nextafter(half, 1e9));
  }
  auto rng = test::Rng(10);
  std::uniform_real_distribution<double> any(-5e8, 5e8);
  for (int i = 0; i < 1000; ++i) cases.push_back(any(rng));
  Eigen::MatrixXd values(static_cast<Eigen::Index>(cases.size()), 1);
  std::string expected;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    values(static_cast<Eigen::Index>(i), 0) = cases[i];
    expected += std::to_string(i) + " " + std::to_string(std::llround(cases[i])) + "\n";
  }
  test::TempDir dir;
  WriteFap(UniformFapStream{"r", 60.0, {}, {3}, values}, dir / "r.fap");
  std::string data;  // the data lines only
  std::istringstream text(ReadFileBytes(dir / "r.fap"));
  std::string line;
  std::getline(text, line);  // header
  while (std::getline(text, line) && std::getline(text, line)) data += line + "\n";
  EXPECT_EQ(data, expected);
}

TEST(FapFile, RoundTripIsExactForIntegerValues) {
  const core::FapSequence faps = RandomFaps(1, 200);
  test::TempDir dir;
  WriteFap(faps, dir / "r.fap");
  const core::FapSequence back = ReadFap(dir / "r.fap");
  EXPECT_EQ(back.name, faps.name);
  EXPECT_EQ(back.comments, faps.comments);
  ASSERT_EQ(back.frame_count(), faps.frame_count());
  EXPECT_TRUE((back.mask.array() == faps.mask.array()).all());
  EXPECT_TRUE((back.values.array() == faps.values.array()).all());
  for (std::int64_t f = 0; f < faps.frame_count(); ++f) {
    if (faps.IsSent(f, 1)) {
      EXPECT_EQ(back.viseme[static_cast<size_t>(f)], faps.viseme[static_cast<size_t>(f)]);
    }
    if (faps.IsSent(f, 2)) {
      EXPECT_EQ(back.expression[static_cast<size_t>(f)], faps.expression[static_cast<size_t>(f)]);
    }
  }
  EXPECT_TRUE(SniffFap(std::span(reinterpret_cast<const std::uint8_t*>("2.1 x 25 3\n"), 11)));
  EXPECT_FALSE(SniffFap(std::span(reinterpret_cast<const std::uint8_t*>("2.2 x 25 3\n"), 11)));
}

void ExpectError(const std::string& text, int line, const std::string& needle) {
  try {
    ParseFap(text, "bad.fap");
    FAIL() << "accepted";
  } catch (const FormatError& error) {
    EXPECT_EQ(error.path(), "bad.fap");
    ASSERT_TRUE(error.position().line.has_value()) << error.what();
    EXPECT_EQ(*error.position().line, static_cast<std::uint64_t>(line)) << error.what();
    EXPECT_NE(std::string(error.what()).find(needle), std::string::npos) << error.what();
  }
}

TEST(FapFile, BadInputNamesLineAndExpectation) {
  const std::string zeros = std::string(67, '0');
  const std::string mask3 = "001" + std::string(65, '0');
  ExpectError("", 1, "header");
  ExpectError("2.1 x 25\n", 1, "header");
  ExpectError("2.1 x -5 1\n", 1, "frame rate");
  ExpectError("2.1 x 25 1000000000\n", 1, "frame count the file can hold");
  ExpectError("2.1 x 25 2\n" + mask3 + "\n0 5\n", 4, "mask line of frame 1");
  ExpectError("2.1 x 25 1\n" + zeros + "\n", 2, "mask of 68 flags");
  ExpectError("2.1 x 25 1\n" + mask3 + "\n0 5 6\n", 3, "2 tokens");
  ExpectError("2.1 x 25 1\n" + mask3 + "\n0 nan\n", 3, "FAP 3");
  ExpectError("2.1 x 25 1\n" + mask3 + "\n0 1e300\n", 3, "FAP 3");
  ExpectError("2.1 x 25 1\n" + mask3 + "\n0 5\n" + mask3 + "\n", 4, "end of the file");
}

TEST(FapFile, WriterRejectsValuesTheFormatCannotHold) {
  core::FapSequence faps(1, 25.0);
  faps.Set(0, 3, std::numeric_limits<double>::quiet_NaN());
  EXPECT_THROW(SerializeFap(faps), Error);
}

}  // namespace
}  // namespace facecap::io
