#pragma once
// Helpers shared by the test suites: the seed, fixture folders found by absolute path, the real
// third-party files, temporary folders.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <utility>

#include <gtest/gtest.h>

namespace facecap::test {

std::uint64_t Seed();
void SetSeed(std::uint64_t seed);
// A generator seeded from Seed() and `salt`, so tests in one binary draw independent streams.
std::mt19937_64 Rng(std::uint64_t salt = 0);

// <source root> (from the build), for tests/data fixtures and data/ defaults.
std::filesystem::path SourceDir();
// The folder of real third-party files: $FACECAP_REAL_DATA, else ../shared/data/real beside the
// source root; nullopt when it does not exist.
std::optional<std::filesystem::path> RealDataDir();

// A fresh folder under the system temp dir, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// `path` in single quotes, for a shell command line.
std::string Quote(const std::filesystem::path& path);
// Runs a shell command to completion; its exit status and output (stdout and stderr).
std::pair<int, std::string> RunCommand(const std::string& command);

std::string ReadText(const std::filesystem::path& path);
void WriteText(const std::filesystem::path& path, const std::string& text);

}  // namespace facecap::test

// Declares `var` as the real-data path `relative` (e.g. "c3d/qtm/Qualisys.c3d"), or skips the test
// with a clear message when the real-data folder or that file is absent.
#define FACECAP_REAL_FILE(var, relative)                                                          \
  const auto var##_root = ::facecap::test::RealDataDir();                                         \
  if (!var##_root) GTEST_SKIP() << "real third-party data not found: set FACECAP_REAL_DATA";      \
  const std::filesystem::path var = *var##_root / (relative);                                     \
  if (!std::filesystem::exists(var)) GTEST_SKIP() << "real data file missing: " << var.string()
