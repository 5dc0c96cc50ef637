// Reading refuses what is not a regular file (a FIFO would block the reader forever, a device
// stream without end), and an atomic write removes the temporaries killed writers left for its
// path, and only those.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/c3d.h"
#include "core/io/file_util.h"
#include "core/io/registry.h"
#include "core/marker_layout.h"
#include "core/speech/prompts.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

namespace fs = std::filesystem;

// The IoError of `read`, which must name `path` and `kind`.
template <typename Read>
void ExpectRefused(Read&& read, const fs::path& path, const std::string& kind) {
  try {
    read();
    ADD_FAILURE() << path << " was read";
  } catch (const IoError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find(kind), std::string::npos) << message;
    EXPECT_NE(message.find("not a regular file"), std::string::npos) << message;
  }
}

// Every reader refuses a FIFO before opening it: none of these calls may block (a FIFO without a
// writer blocks open() for reading), so the test finishing at all is part of what it checks.
TEST(FileSafety, EveryReaderRefusesAFifo) {
  test::TempDir dir;
  const fs::path fifo = dir / "take.c3d";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ExpectRefused([&] { RequireRegularFile(fifo); }, fifo, "FIFO");
  ExpectRefused([&] { ReadFileBytes(fifo); }, fifo, "FIFO");
  ExpectRefused([&] { ReadFileHead(fifo, 4096); }, fifo, "FIFO");
  ExpectRefused([&] { DetectFormat(fifo); }, fifo, "FIFO");
  ExpectRefused([&] { ReadC3d(fifo); }, fifo, "FIFO");
  ExpectRefused([&] { ReadAudio(fifo); }, fifo, "FIFO");
  ExpectRefused([&] { core::MarkerLayout::Load(fifo); }, fifo, "FIFO");
  ExpectRefused([&] { core::LoadPrompts(fifo); }, fifo, "FIFO");
}

TEST(FileSafety, DevicesAndFoldersAreRefused) {
  ExpectRefused([&] { ReadFileBytes("/dev/zero"); }, "/dev/zero", "character device");
  ExpectRefused([&] { ReadAudio("/dev/zero"); }, "/dev/zero", "character device");
  test::TempDir dir;
  ExpectRefused([&] { ReadFileBytes(dir.path()); }, dir.path(), "folder");
  EXPECT_THROW(ReadFileBytes(dir / "absent"), IoError);
  // A regular file behind a symbolic link is a regular file.
  test::WriteText(dir / "real.txt", "bytes");
  fs::create_symlink(dir / "real.txt", dir / "link.txt");
  EXPECT_EQ(ReadFileBytes(dir / "link.txt"), "bytes");
}

// A pid that ran and has been reaped: no process has it (until the kernel reuses it).
pid_t DeadPid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

TEST(FileSafety, AtomicWriteRemovesStaleTemporariesOfItsPathOnly) {
  test::TempDir dir;
  const fs::path out = dir / "take.trc";
  const pid_t dead = DeadPid();
  const std::string stale = "take.trc.tmp-" + std::to_string(dead) + "-17";
  const std::string live = "take.trc.tmp-" + std::to_string(::getppid()) + "-3";   // a running process
  const std::string other = "other.trc.tmp-" + std::to_string(dead) + "-17";      // another path's
  const std::string lookalike = "take.trc.tmp-" + std::to_string(dead) + "-x";    // not our naming
  for (const auto& name : {stale, live, other, lookalike}) test::WriteText(dir / name, "partial");
  WriteFileAtomically(out, "complete");
  EXPECT_EQ(test::ReadText(out), "complete");
  EXPECT_FALSE(fs::exists(dir / stale));
  EXPECT_TRUE(fs::exists(dir / live));
  EXPECT_TRUE(fs::exists(dir / other));
  EXPECT_TRUE(fs::exists(dir / lookalike));

  // A later stale temporary (another killed writer) goes at the next write too.
  const std::string later = "take.trc.tmp-" + std::to_string(DeadPid()) + "-99";
  test::WriteText(dir / later, "partial");
  WriteFileAtomically(out, "again");
  EXPECT_FALSE(fs::exists(dir / later));
  EXPECT_TRUE(fs::exists(dir / live));
  EXPECT_EQ(RemoveStaleTemporaries(out), 0);
}

TEST(FileSafety, AudioWriterUsesTheSameNamingAndCleansUp) {
  test::TempDir dir;
  const fs::path out = dir / "audio.wav";
  const std::string stale = "audio.wav.tmp-" + std::to_string(DeadPid()) + "-5";
  test::WriteText(dir / stale, "partial");
  WriteAudio(core::AudioTrack(1, 100, 8000), out);
  EXPECT_FALSE(fs::exists(dir / stale));
  const std::string name = TemporaryPathFor(out).filename().string();
  EXPECT_EQ(name.rfind("audio.wav.tmp-" + std::to_string(::getpid()) + "-", 0), 0u) << name;
  int entries = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) entries += entry.is_regular_file();
  EXPECT_EQ(entries, 1);
}

}  // namespace
}  // namespace facecap::io
