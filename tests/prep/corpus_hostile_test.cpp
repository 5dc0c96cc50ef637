// prep::ReadCorpus on damaged and hostile corpus.h5 files (issue 14): every single-byte mutation
// of a corpus our exporter wrote either reads or throws a FormatError naming the file — never a
// crash, a hang or an allocation the file cannot back; datasets that declare millions of rows of
// fill values, or more bytes than the file holds, are refused before anything is allocated; HDF5
// features outside the corpus format are refused by name. Each read runs in a forked child under
// an address-space limit, so a crash or a memory bomb fails the test instead of ending it.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <hdf5.h>

#include <gtest/gtest.h>

#include <csignal>
#include <cstring>
#include <fstream>
#include <iterator>
#include <map>

#include "core/error.h"
#include "prep/corpus_reader.h"
#include "tests/prep/tiny_corpus.h"
#include "tests/test_support.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;

// How one read in a child ended.
enum class Outcome { kRead, kFormatErrorNamingFile, kFormatErrorWithoutFile, kOtherError, kOtherException, kCrash };

const char* ToString(Outcome outcome) {
  switch (outcome) {
    case Outcome::kRead: return "read";
    case Outcome::kFormatErrorNamingFile: return "FormatError naming the file";
    case Outcome::kFormatErrorWithoutFile: return "FormatError without the file name";
    case Outcome::kOtherError: return "another facecap::Error";
    case Outcome::kOtherException: return "a non-facecap exception";
    case Outcome::kCrash: return "a crash (signal)";
  }
  return "?";
}

struct ChildRead {
  Outcome outcome = Outcome::kCrash;
  int signal = 0;
  std::string message;  // what() of the exception, or the signal
  long peak_rss_kib = 0;
};

constexpr std::size_t kAddressSpaceMib = 1024;

// Reads `path` in a forked child limited to kAddressSpaceMib of address space and 60 s of CPU
// (a watchdog for loops, not a timing assertion); the message comes back through a pipe.
ChildRead ReadInChild(const fs::path& path) {
  int pipe_fds[2];
  if (pipe(pipe_fds) != 0) return {};
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    close(pipe_fds[0]);
    const rlimit memory{kAddressSpaceMib << 20, kAddressSpaceMib << 20};
    setrlimit(RLIMIT_AS, &memory);
    const rlimit cpu{60, 60};
    setrlimit(RLIMIT_CPU, &cpu);
    Outcome outcome = Outcome::kRead;
    std::string message;
    try {
      prep::ReadCorpus(path);
    } catch (const FormatError& e) {
      message = e.what();
      outcome = e.path() == path.string() && message.find(path.filename().string()) != std::string::npos
                    ? Outcome::kFormatErrorNamingFile
                    : Outcome::kFormatErrorWithoutFile;
    } catch (const Error& e) {
      message = e.what();
      outcome = Outcome::kOtherError;
    } catch (const std::exception& e) {
      message = e.what();
      outcome = Outcome::kOtherException;
    }
    const auto written = write(pipe_fds[1], message.data(), message.size());
    (void)written;
    _exit(static_cast<int>(outcome));
  }
  close(pipe_fds[1]);
  ChildRead result;
  char buffer[4096];
  for (ssize_t got; (got = read(pipe_fds[0], buffer, sizeof buffer)) > 0;)
    result.message.append(buffer, static_cast<std::size_t>(got));
  close(pipe_fds[0]);
  int status = 0;
  rusage usage{};
  if (wait4(pid, &status, 0, &usage) != pid) return result;
  result.peak_rss_kib = usage.ru_maxrss;
  if (WIFEXITED(status) && WEXITSTATUS(status) <= static_cast<int>(Outcome::kOtherException)) {
    result.outcome = static_cast<Outcome>(WEXITSTATUS(status));
  } else {
    result.outcome = Outcome::kCrash;
    result.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    result.message = "signal " + std::to_string(result.signal) + " (" + strsignal(result.signal) + ")";
  }
  return result;
}

std::string Bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
}

TEST(CorpusHostile, EverySeededByteFlipReadsOrNamesTheFile) {
  const TempDir dir;
  const fs::path original = dir / "tiny.h5";
  WriteTinyCorpus(original);
  ASSERT_EQ(ReadInChild(original).outcome, Outcome::kRead);
  const std::string bytes = Bytes(original);
  auto rng = Rng(14);
  std::uniform_int_distribution<std::size_t> offset_of(0, bytes.size() - 1);
  std::uniform_int_distribution<int> mask_of(1, 255);
  std::map<Outcome, int> counts;
  for (int i = 0; i < 150; ++i) {
    const std::size_t offset = offset_of(rng);
    const int mask = mask_of(rng);
    std::string mutated = bytes;
    mutated[offset] = static_cast<char>(mutated[offset] ^ mask);
    const fs::path path = dir / ("mutation" + std::to_string(i) + ".h5");
    WriteBytes(path, mutated);
    const ChildRead read = ReadInChild(path);
    ++counts[read.outcome];
    EXPECT_TRUE(read.outcome == Outcome::kRead || read.outcome == Outcome::kFormatErrorNamingFile)
        << "byte " << offset << " ^= " << mask << ": " << ToString(read.outcome) << ": " << read.message;
    fs::remove(path);
  }
  // The mutations reach the structures, not only the values: many are refused.
  EXPECT_GE(counts[Outcome::kFormatErrorNamingFile], 10);
  EXPECT_GE(counts[Outcome::kRead], 10);
}

// The fill-value bomb of issue 14: datasets declaring 3M rows with no storage behind them.
TEST(CorpusHostile, RowsWithoutStoredDataAreRefusedBeforeAllocating) {
  const TempDir dir;
  const fs::path path = dir / "bomb.h5";
  WriteTinyCorpus(path);
  DeclareRowsWithoutData(path, 3'000'000);
  EXPECT_LT(fs::file_size(path), 64u << 10);
  const ChildRead read = ReadInChild(path);
  EXPECT_EQ(read.outcome, Outcome::kFormatErrorNamingFile) << ToString(read.outcome) << ": " << read.message;
  EXPECT_NE(read.message.find("/utterances/s100-happy-1/faps: declares 114000000 values but has no data stored"),
            std::string::npos)
      << read.message;
  EXPECT_LT(read.peak_rss_kib, 300 * 1024);
}

// A dataspace that claims more rows than its storage holds (here 3M rows over 12 rows of bytes).
TEST(CorpusHostile, DeclaredShapesBeyondTheStoredBytesAreRefused) {
  const TempDir dir;
  const fs::path path = dir / "lying.h5";
  WriteTinyCorpus(path);
  std::string bytes = Bytes(path);
  // The faps dataspace message: version 1, rank 2, max dims present, then dims 12 × 38 twice.
  std::string pattern("\x01\x02\x01\x00\x00\x00\x00\x00", 8);
  for (std::uint64_t dim : {12, 38, 12, 38})
    for (int b = 0; b < 8; ++b) pattern.push_back(static_cast<char>((dim >> (8 * b)) & 0xFF));
  int patched = 0;
  for (auto at = bytes.find(pattern); at != std::string::npos; at = bytes.find(pattern, at + 1), ++patched) {
    const std::uint64_t rows = 3'000'000;
    for (int b = 0; b < 8; ++b)
      bytes[at + 8 + static_cast<std::size_t>(b)] = static_cast<char>((rows >> (8 * b)) & 0xFF);
  }
  ASSERT_EQ(patched, 2);  // one faps dataset per utterance
  WriteBytes(path, bytes);
  const ChildRead read = ReadInChild(path);
  EXPECT_EQ(read.outcome, Outcome::kFormatErrorNamingFile) << ToString(read.outcome) << ": " << read.message;
  EXPECT_NE(read.message.find("/utterances/s100-happy-1/faps: stores 1824 bytes, its shape needs 114000000 × 4"),
            std::string::npos)
      << read.message;
  EXPECT_LT(read.peak_rss_kib, 300 * 1024);
}

// libhdf5 1.10 copies a global heap object by the size the heap claims (SIGSEGV before).
TEST(CorpusHostile, DamagedHeapStringNamesTheAttribute) {
  const TempDir dir;
  const fs::path path = dir / "heap.h5";
  WriteTinyCorpus(path);
  const std::uint64_t offset = DamageHeapStringSize(path, "facecap-corpus", std::uint64_t{1} << 40);
  const ChildRead read = ReadInChild(path);
  EXPECT_EQ(read.outcome, Outcome::kFormatErrorNamingFile) << ToString(read.outcome) << ": " << read.message;
  EXPECT_NE(read.message.find("at byte " + std::to_string(offset - 8) + ": / attribute \"format\": global heap object"),
            std::string::npos)
      << read.message;
}

TEST(CorpusHostile, ReadsFromMemoryAsFromTheFile) {
  const TempDir dir;
  const fs::path path = dir / "tiny.h5";
  WriteTinyCorpus(path, {.utterances = 3, .frames = 5, .markers = 2, .fap_map = true, .seed = Seed()});
  const prep::Corpus from_file = prep::ReadCorpus(path);
  const prep::Corpus from_memory = prep::ReadCorpusBytes(Bytes(path), "tiny.h5");
  ASSERT_EQ(from_memory.utterances.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(from_memory.utterances[i].id, from_file.utterances[i].id);
    EXPECT_EQ(from_memory.utterances[i].faps, from_file.utterances[i].faps);
    EXPECT_EQ(from_memory.utterances[i].markers, from_file.utterances[i].markers);
    EXPECT_EQ(from_memory.utterances[i].flags, from_file.utterances[i].flags);
  }
  try {
    prep::ReadCorpusBytes(Bytes(path).substr(0, 3000), "cut.h5");
    ADD_FAILURE() << "read a truncated corpus";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.path(), "cut.h5");
    EXPECT_NE(std::string(e.what()).find("truncated?"), std::string::npos) << e.what();
  }
}

// More utterances than one symbol table node holds: the group's B-tree gets an inner level.
TEST(CorpusHostile, ReadsGroupsSpreadOverSeveralTreeLevels) {
  const TempDir dir;
  const fs::path path = dir / "many.h5";
  WriteTinyCorpus(path, {.utterances = 300, .frames = 2, .markers = 1, .fap_map = false, .seed = Seed()});
  const prep::Corpus corpus = prep::ReadCorpus(path, {.markers = true, .emotion = std::string("happy")});
  ASSERT_EQ(corpus.utterances.size(), 150u);
  for (std::size_t i = 1; i < corpus.utterances.size(); ++i)
    EXPECT_LT(corpus.utterances[i - 1].id, corpus.utterances[i].id);
  EXPECT_EQ(corpus.utterances.front().id, "s100-happy-1");
  EXPECT_EQ(corpus.utterances.back().id, "s249-happy-1");
  EXPECT_EQ(corpus.utterances.back().faps.rows(), 2);
}

// A corpus rewritten by another tool with HDF5 features the corpus format does not use.
void ExpectRefused(const fs::path& path, const std::vector<std::string>& needles) {
  try {
    prep::ReadCorpus(path);
    ADD_FAILURE() << "read " << path << "; expected " << needles.front();
  } catch (const FormatError& e) {
    for (const auto& needle : needles) EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(CorpusHostile, RefusesHdf5FeaturesOutsideTheCorpusFormat) {
  const TempDir dir;
  const fs::path chunked = dir / "chunked.h5";
  WriteTinyCorpus(chunked);
  {
    const hid_t file = H5Fopen(chunked.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    const hid_t group = H5Gopen2(file, "utterances/s100-happy-1", H5P_DEFAULT);
    H5Ldelete(group, "faps", H5P_DEFAULT);
    const hsize_t dims[2] = {12, 38}, chunk[2] = {4, 38};
    const hid_t space = H5Screate_simple(2, dims, nullptr);
    const hid_t create = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(create, 2, chunk);
    H5Pset_deflate(create, 6);
    std::vector<float> zeros(12 * 38, 0.0f);
    const hid_t set = H5Dcreate2(group, "faps", H5T_IEEE_F32LE, space, H5P_DEFAULT, create, H5P_DEFAULT);
    H5Dwrite(set, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, zeros.data());
    H5Dclose(set);
    H5Pclose(create);
    H5Sclose(space);
    H5Gclose(group);
    H5Fclose(file);
  }
  // Chunked layout and the deflate filter: whichever message comes first is named.
  ExpectRefused(chunked, {"chunked.h5 at byte ", "/utterances/s100-happy-1/faps: ", "is not in the corpus format"});

  const fs::path newest = dir / "newest.h5";
  {
    const hid_t access = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_libver_bounds(access, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    const hid_t file = H5Fcreate(newest.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, access);
    H5Fclose(file);
    H5Pclose(access);
  }
  ExpectRefused(newest, {"superblock: version 3 (HDF5's newest file format) is not the corpus format"});
  const fs::path text = dir / "text.h5";
  WriteText(text, "not HDF5 at all\n");
  ExpectRefused(text, {"text.h5 at byte 0: expected an HDF5 file"});
}

}  // namespace
}  // namespace facecap::test
