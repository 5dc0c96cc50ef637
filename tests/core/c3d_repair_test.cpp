// A damaged C3D that the reader can still read says what it had to assume: ParseC3dWithRepairs
// lists each repair, and ReadC3d/ParseC3d log them as warnings naming the file. A file that follows
// the standard has no repairs and logs nothing.
#include <sstream>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "core/log.h"
#include "tests/core/c3d_builder.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

using test::C3dFile;
using test::C3dFloat;
using test::C3dInt16;

using test::Bytes;

// Two markers, three frames of float data: a small sound file to damage.
C3dFile Sound() {
  C3dFile file;
  file.points = 2;
  file.first_frame = 1;
  file.last_frame = 3;
  file.parameters = {C3dInt16("POINT", "USED", 2), C3dFloat("POINT", "SCALE", -0.1f),
                     C3dFloat("POINT", "RATE", 100.0f), {"POINT", "LABELS", -1, {2, 2}, {'M', 'a', 'M', 'b'}}};
  for (int f = 0; f < 3; ++f)
    for (int m = 0; m < 2; ++m)
      for (float v : {10.0f * f, 1.0f * m, 5.0f, 0.0f}) file.data.append(reinterpret_cast<const char*>(&v), 4);
  return file;
}

// Byte offset of the record named `name` in the parameter section (names are unique in Sound()).
std::size_t RecordAt(const std::string& bytes, const std::string& name) {
  const std::size_t at = bytes.find(name, 512);
  EXPECT_NE(at, std::string::npos) << name;
  return at - 2;
}

void Patch16(std::string& bytes, std::size_t at, std::int16_t value) {
  bytes[at] = static_cast<char>(value & 0xff);
  bytes[at + 1] = static_cast<char>((value >> 8) & 0xff);
}

// The one repair made, which must name every word in `words`; the take must still be read.
void ExpectRepair(const std::string& bytes, const std::vector<std::string>& words) {
  const C3dReadResult result = ParseC3dWithRepairs(Bytes(bytes), "damaged.c3d");
  ASSERT_FALSE(result.repairs.empty()) << "no repair reported";
  std::string all;
  for (const auto& repair : result.repairs) all += repair + "\n";
  for (const auto& word : words) EXPECT_NE(all.find(word), std::string::npos) << word << " in:\n" << all;
  EXPECT_EQ(result.take.marker_count(), 2);
  EXPECT_EQ(result.take.frame_count(), 3);
}

TEST(C3dRepair, SoundFilesHaveNone) {
  const C3dReadResult built = ParseC3dWithRepairs(Bytes(Sound().Build()), "sound.c3d");
  EXPECT_TRUE(built.repairs.empty()) << built.repairs.front();
  EXPECT_EQ(built.take.marker_names, (std::vector<std::string>{"Ma", "Mb"}));
  core::Take take({"a", "b"}, 4, 60.0);
  take.analog.push_back({"EMG", "V", "", 120.0, std::vector<float>(8, 0.5f)});
  const C3dReadResult ours = ParseC3dWithRepairs(Bytes(SerializeC3d(take)), "ours.c3d");
  EXPECT_TRUE(ours.repairs.empty()) << ours.repairs.front();
}

TEST(C3dRepair, UnusableDataStartFallsBackToTheHeader) {
  C3dFile file = Sound();
  file.parameters.push_back(C3dInt16("POINT", "DATA_START", 0));
  ExpectRepair(file.Build(), {"POINT:DATA_START = 0", "header word 9"});
}

TEST(C3dRepair, RecordsPastTheDeclaredBlockCountAreRead) {
  C3dFile file = Sound();
  // Enough records to need a second parameter block, then declare only one.
  for (int i = 0; i < 40; ++i) file.parameters.push_back(C3dFloat("EXTRA", "VALUE" + std::to_string(i), 1.0f * i));
  std::string bytes = file.Build();
  ASSERT_EQ(static_cast<int>(bytes[512 + 2]), 2);
  bytes[512 + 2] = 1;
  ExpectRepair(bytes, {"1 block", "read"});
}

TEST(C3dRepair, ChainRunningIntoTheDataIsEnded) {
  std::string bytes = Sound().Build();
  // The last record's offset points far past the parameter section (as sample02's SGI files).
  const std::size_t labels = RecordAt(bytes, "LABELS");
  Patch16(bytes, labels + 2 + 6, 16129);
  ExpectRepair(bytes, {"\"LABELS\"", "data start"});
}

TEST(C3dRepair, OffsetIntoTheOwnDescriptionCutsTheDescription) {
  // A writer that leaves out the description-length byte and counts its offset without it: the
  // next record then starts where the description length should be (BTK's badParameterOffset).
  std::string bytes = Sound().Build();
  const std::size_t rate = RecordAt(bytes, "RATE");
  const std::size_t offset_at = rate + 2 + 4;
  const std::size_t description_at = offset_at + 2 + 2 + 4;  // type, dims, float data
  ASSERT_EQ(bytes[description_at], '\0');
  bytes.erase(description_at, 1);
  bytes.insert(2 * 512 - 1, 1, '\0');  // keep the data start where it was
  Patch16(bytes, offset_at, 2 + 2 + 4);
  ExpectRepair(bytes, {"POINT:RATE", "description"});
}

TEST(C3dRepair, ParameterOfAnUndefinedGroupIsDropped) {
  C3dFile file = Sound();
  file.parameters.push_back(C3dFloat("POINT", "X_SCREEN", 1.0f));
  std::string bytes = file.Build();
  bytes[RecordAt(bytes, "X_SCREEN") + 1] = 9;  // group 9 is never defined
  ExpectRepair(bytes, {"X_SCREEN", "undefined group 9", "dropped"});
}

// ReadC3d and ParseC3d log every repair as a warning naming the file; a sound file logs nothing.
class CapturedLog {
 public:
  CapturedLog() : sink_(std::make_shared<spdlog::sinks::ostream_sink_mt>(stream_)) {
    sink_->set_pattern("[%l] %v");
    Log().sinks().push_back(sink_);
  }
  ~CapturedLog() { Log().sinks().pop_back(); }
  std::string text() const { return stream_.str(); }

 private:
  std::ostringstream stream_;
  std::shared_ptr<spdlog::sinks::ostream_sink_mt> sink_;
};

TEST(C3dRepair, ReadingLogsRepairsAsWarnings) {
  C3dFile file = Sound();
  file.parameters.push_back(C3dInt16("POINT", "DATA_START", 0));
  test::TempDir dir;
  test::WriteText(dir / "damaged.c3d", file.Build());
  test::WriteText(dir / "sound.c3d", Sound().Build());
  {
    CapturedLog log;
    ReadC3d(dir / "sound.c3d");
    EXPECT_EQ(log.text(), "");
  }
  CapturedLog log;
  const core::Take take = ReadC3d(dir / "damaged.c3d");
  EXPECT_EQ(take.frame_count(), 3);
  const std::string text = log.text();
  EXPECT_NE(text.find("[warning]"), std::string::npos) << text;
  EXPECT_NE(text.find("damaged.c3d"), std::string::npos) << text;
  EXPECT_NE(text.find("repaired"), std::string::npos) << text;
  EXPECT_NE(text.find("POINT:DATA_START"), std::string::npos) << text;
}

// The real damaged files each report what was repaired; the c3d.org and QTM files that follow the
// standard report nothing.
TEST(C3dRepair, RealFiles) {
  FACECAP_REAL_FILE(dir, "c3d");
  const std::vector<std::pair<std::string, std::string>> damaged = {
      {"broken/bad_parameter_section.c3d", "data start"},
      {"broken/badParameterOffset.c3d", "description"},
      {"broken/parameterOverflow.c3d", "46 blocks"},
      {"broken/data_start_zero_Dance.c3d", "POINT:DATA_START = 0"},
      {"c3d.org/sample02/sgi_int.c3d", "data start"},
  };
  for (const auto& [name, word] : damaged) {
    const C3dReadResult result = ReadC3dWithRepairs(dir / name);
    std::string all;
    for (const auto& repair : result.repairs) all += repair + "\n";
    EXPECT_NE(all.find(word), std::string::npos) << name << ":\n" << all;
  }
  for (const char* name : {"c3d.org/sample01/Eb015pi.c3d", "c3d.org/sample01/Eb015sr.c3d",
                           "c3d.org/sample01/Eb015vr.c3d", "c3d.org/sample02/pc_int.c3d",
                           "c3d.org/sample08/TESTDPI.c3d", "c3d.org/MyCube.c3d", "qtm/Qualisys.c3d",
                           "qtm/FP_Type3.c3d"}) {
    const C3dReadResult result = ReadC3dWithRepairs(dir / name);
    EXPECT_TRUE(result.repairs.empty()) << name << ": " << result.repairs.front();
  }
}

}  // namespace
}  // namespace facecap::io
