#include "tests/test_support.h"

#include <stdlib.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace facecap::test {
namespace {
std::uint64_t g_seed = 20261212;
}

std::uint64_t Seed() { return g_seed; }
void SetSeed(std::uint64_t seed) { g_seed = seed; }
std::mt19937_64 Rng(std::uint64_t salt) { return std::mt19937_64(g_seed * 0x9E3779B97F4A7C15ull + salt); }

std::filesystem::path SourceDir() { return FACECAP_SOURCE_DIR; }

std::optional<std::filesystem::path> RealDataDir() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("FACECAP_REAL_DATA"); env && *env) dir = env;
  else dir = SourceDir().parent_path() / "shared" / "data" / "real";
  if (!std::filesystem::is_directory(dir)) return std::nullopt;
  return dir;
}

TempDir::TempDir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "facecap-test-XXXXXX").string();
  if (!::mkdtemp(pattern.data())) throw std::runtime_error("mkdtemp failed");
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

std::string Quote(const std::filesystem::path& path) { return "'" + path.string() + "'"; }

std::pair<int, std::string> RunCommand(const std::string& command) {
  std::string out;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {-1, out};
  std::array<char, 4096> buffer{};
  std::size_t got = 0;
  while ((got = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) out.append(buffer.data(), got);
  const int raw = pclose(pipe);
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, out};
}

}  // namespace facecap::test
