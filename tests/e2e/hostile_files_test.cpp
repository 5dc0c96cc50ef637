// The real `facecap` binary handed hostile files (issue 14): C3D counts from parameters that no
// byte of the file backs, a FLAC declaring 1.3e9 samples, a FIFO, a damaged C3D that is repaired
// on reading. Each bomb runs under an address-space limit and must end with exit 1, a message
// naming the file and the field, no signal, a small peak memory and no output file.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/io/audio_file.h"
#include "core/io/file_util.h"
#include "tests/core/c3d_builder.h"
#include "tests/e2e/e2e_support.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

// Far above the binary's own mapped libraries, far below what the bombs used to take.
constexpr std::size_t kAddressSpaceMib = 2048;
constexpr long kPeakRssBoundKib = 200 * 1024;

BoundedRun Facecap(const std::vector<std::string>& args) { return RunFacecap(args, kAddressSpaceMib); }

// exit 1 from a facecap::Error (not a crash, not out of memory), naming each of `words`.
void ExpectCleanRefusal(const BoundedRun& run, const std::vector<std::string>& words) {
  EXPECT_EQ(run.signal, 0) << run.output;
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("facecap: error:"), std::string::npos) << run.output;
  EXPECT_EQ(run.output.find("out of memory"), std::string::npos) << run.output;
  for (const auto& word : words) EXPECT_NE(run.output.find(word), std::string::npos) << word << " in: " << run.output;
  EXPECT_LT(run.peak_rss_kib, kPeakRssBoundKib) << run.output;
}

// Nothing named after `out` in its folder: no output and no temporary of it.
void ExpectNothingWritten(const fs::path& out) {
  for (const auto& entry : fs::directory_iterator(out.parent_path()))
    EXPECT_NE(entry.path().filename().string().rfind(out.filename().string(), 0), 0u) << entry.path();
}

C3dFile NoFrames() {
  C3dFile file;
  file.parameters = {C3dFloat("POINT", "SCALE", -1.0f), C3dFloat("POINT", "RATE", 100.0f)};
  return file;
}

struct Bomb {
  const char* name;
  C3dFile file;
  const char* parameter;
};

std::vector<Bomb> C3dBombs() {
  std::vector<Bomb> bombs;
  for (const float used : {2e7f, 1e8f}) {
    Bomb bomb{used < 5e7f ? "point_used_2e7.c3d" : "point_used_1e8.c3d", NoFrames(), "POINT:USED"};
    bomb.file.parameters.push_back(C3dFloat("POINT", "USED", used));
    bombs.push_back(bomb);
  }
  Bomb analog{"analog_used_2e7.c3d", NoFrames(), "ANALOG:USED"};
  analog.file.parameters.push_back(C3dFloat("ANALOG", "USED", 2e7f));
  analog.file.parameters.push_back(C3dFloat("ANALOG", "RATE", 1000.0f));
  bombs.push_back(analog);
  Bomb frames{"frames_2e31.c3d", NoFrames(), "TRIAL:ACTUAL_END_FIELD"};
  frames.file.last_frame = 65535;
  frames.file.parameters.push_back(C3dInt16("POINT", "USED", 0));
  frames.file.parameters.push_back(C3dField32("TRIAL", "ACTUAL_START_FIELD", 1));
  frames.file.parameters.push_back(C3dField32("TRIAL", "ACTUAL_END_FIELD", 0x80000000u));
  bombs.push_back(frames);
  return bombs;
}

TEST(HostileFiles, C3dCountsFromParametersAreBoundedByTheFile) {
  TempDir dir;
  for (const Bomb& bomb : C3dBombs()) {
    SCOPED_TRACE(bomb.name);
    const fs::path file = dir / bomb.name;
    WriteText(file, bomb.file.Build());
    ASSERT_LT(fs::file_size(file), 2048u);  // a 1 KB file
    ExpectCleanRefusal(Facecap({"info", file.string()}), {file.string(), bomb.parameter});
    ExpectCleanRefusal(Facecap({"info", "--json", file.string()}), {file.string(), bomb.parameter});
    for (const char* extension : {".trc", ".tsv", ".c3d"}) {
      const fs::path out = dir / (std::string("out") + extension);
      ExpectCleanRefusal(Facecap({"convert", file.string(), out.string()}), {file.string(), bomb.parameter});
      ExpectNothingWritten(out);
    }
  }
}

std::string SilentFlac(std::int64_t frames, std::uint64_t declared_total) {
  TempDir dir;
  io::WriteAudio(core::AudioTrack(1, frames, 48000), dir / "s.flac");
  std::string flac = io::ReadFileBytes(dir / "s.flac");
  flac[21] = static_cast<char>((static_cast<std::uint8_t>(flac[21]) & 0xf0) | ((declared_total >> 32) & 0x0f));
  for (int i = 0; i < 4; ++i) flac[22 + i] = static_cast<char>((declared_total >> (24 - 8 * i)) & 0xff);
  return flac;
}

TEST(HostileFiles, FlacDeclaringBillionsOfSamplesIsRefused) {
  TempDir dir;
  const fs::path lying = dir / "lying.flac";
  WriteText(lying, SilentFlac(48000, 1300000000));
  ExpectCleanRefusal(Facecap({"info", lying.string()}), {lying.string(), "1300000000 frames"});
  ExpectCleanRefusal(Facecap({"convert", lying.string(), (dir / "out.wav").string()}), {lying.string()});
  ExpectNothingWritten(dir / "out.wav");
  // Silence that really decodes past the allowance, in a file of a few dozen KB.
  const fs::path silence = dir / "silence.flac";
  WriteText(silence, SilentFlac(io::kAudioSampleAllowance + 48000, io::kAudioSampleAllowance + 48000));
  ExpectCleanRefusal(Facecap({"info", silence.string()}), {silence.string(), "cut it into takes"});
}

// Refused at once: under `timeout` so that the bug (open() blocking on a FIFO without a writer)
// fails the test instead of hanging it; the timeout is a safety net, not a measured duration.
TEST(HostileFiles, InfoAndConvertRefuseAFifo) {
  TempDir dir;
  const fs::path fifo = dir / "take.c3d";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"info", fifo.string()}, {"convert", fifo.string(), (dir / "out.trc").string()}}) {
    std::vector<std::string> argv = {"/usr/bin/timeout", "-s", "KILL", "120", FACECAP_CLI};
    argv.insert(argv.end(), args.begin(), args.end());
    const BoundedRun run = RunBounded(argv, kAddressSpaceMib);
    EXPECT_EQ(run.exit_code, 1) << run.output;  // timeout passes the exit code on (killed if it had to)
    EXPECT_NE(run.output.find(fifo.string()), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("FIFO"), std::string::npos) << run.output;
    EXPECT_NE(run.output.find("not a regular file"), std::string::npos) << run.output;
  }
  ExpectNothingWritten(dir / "out.trc");
}

// Two markers, three frames: a sound C3D, and the same with POINT:DATA_START = 0.
C3dFile SoundC3d() {
  C3dFile file;
  file.points = 2;
  file.last_frame = 3;
  file.parameters = {C3dInt16("POINT", "USED", 2), C3dFloat("POINT", "SCALE", -0.1f), C3dFloat("POINT", "RATE", 50.0f)};
  for (int i = 0; i < 3 * 2; ++i)
    for (float v : {1.0f * i, 2.0f, 3.0f, 0.0f}) file.data.append(reinterpret_cast<const char*>(&v), 4);
  return file;
}

TEST(HostileFiles, ARepairedC3dIsReportedAsAWarning) {
  TempDir dir;
  C3dFile damaged = SoundC3d();
  damaged.parameters.push_back(C3dInt16("POINT", "DATA_START", 0));
  WriteText(dir / "damaged.c3d", damaged.Build());
  WriteText(dir / "sound.c3d", SoundC3d().Build());
  const BoundedRun repaired = Facecap({"info", (dir / "damaged.c3d").string()});
  EXPECT_EQ(repaired.exit_code, 0) << repaired.output;
  EXPECT_NE(repaired.output.find("[warning]"), std::string::npos) << repaired.output;
  EXPECT_NE(repaired.output.find((dir / "damaged.c3d").string() + ": damaged C3D repaired on reading"),
            std::string::npos)
      << repaired.output;
  EXPECT_NE(repaired.output.find("POINT:DATA_START = 0"), std::string::npos) << repaired.output;
  const BoundedRun converted =
      Facecap({"convert", (dir / "damaged.c3d").string(), (dir / "out.trc").string()});
  EXPECT_EQ(converted.exit_code, 0) << converted.output;
  EXPECT_NE(converted.output.find("repaired on reading"), std::string::npos) << converted.output;
  const BoundedRun sound = Facecap({"info", (dir / "sound.c3d").string()});
  EXPECT_EQ(sound.exit_code, 0) << sound.output;
  EXPECT_EQ(sound.output.find("warning"), std::string::npos) << sound.output;
  EXPECT_EQ(sound.output.find("repaired"), std::string::npos) << sound.output;
}

TEST(HostileFiles, RealDamagedSamplesWarnAndCleanOnesDoNot) {
  FACECAP_REAL_FILE(dir, "c3d");
  const BoundedRun dance = Facecap({"info", (dir / "broken/data_start_zero_Dance.c3d").string()});
  EXPECT_EQ(dance.exit_code, 0) << dance.output;
  EXPECT_NE(dance.output.find("[warning]"), std::string::npos) << dance.output;
  EXPECT_NE(dance.output.find("POINT:DATA_START = 0"), std::string::npos) << dance.output;
  const BoundedRun clean = Facecap({"info", (dir / "c3d.org/sample01/Eb015pi.c3d").string()});
  EXPECT_EQ(clean.exit_code, 0) << clean.output;
  EXPECT_EQ(clean.output.find("warning"), std::string::npos) << clean.output;
}

// A killed convert leaves "<out>.tmp-<pid>-<n>"; the next convert to that path removes it.
TEST(HostileFiles, ConvertRemovesTheTemporaryAKilledConvertLeft) {
  TempDir dir;
  WriteText(dir / "sound.c3d", SoundC3d().Build());
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const fs::path stale = dir / ("out.trc.tmp-" + std::to_string(child) + "-1");
  WriteText(stale, "PathFileType\t4\t(X/Y/Z)\tout.trc\npartial");
  const BoundedRun run = Facecap({"convert", (dir / "sound.c3d").string(), (dir / "out.trc").string()});
  EXPECT_EQ(run.exit_code, 0) << run.output;
  EXPECT_TRUE(fs::exists(dir / "out.trc"));
  EXPECT_FALSE(fs::exists(stale));
}

}  // namespace
}  // namespace facecap::test
