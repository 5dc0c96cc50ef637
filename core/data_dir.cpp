#include "core/data_dir.h"

#include <unistd.h>

#include <cstdlib>
#include <vector>

#include "core/error.h"

namespace facecap::core {
namespace {

std::filesystem::path ExecutableDir() {
  std::error_code error;
  const auto self = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::path() : self.parent_path();
}

}  // namespace

std::filesystem::path DataDir() {
  std::vector<std::filesystem::path> candidates;
  if (const char* env = std::getenv("FACECAP_DATA_DIR"); env && *env) candidates.emplace_back(env);
  candidates.emplace_back(FACECAP_SOURCE_DATA_DIR);
  if (const auto exe = ExecutableDir(); !exe.empty()) candidates.push_back(exe / ".." / "share" / "facecap" / "data");
  std::string looked;
  for (const auto& candidate : candidates) {
    std::error_code error;
    if (std::filesystem::is_directory(candidate, error)) return candidate;
    looked += (looked.empty() ? "" : ", ") + candidate.string();
  }
  throw IoError("cannot find facecap's data folder (looked in " + looked + "); set FACECAP_DATA_DIR");
}

std::filesystem::path DataFile(const std::string& relative) {
  const std::filesystem::path path = DataDir() / relative;
  std::error_code error;
  if (!std::filesystem::exists(path, error)) throw IoError("missing data file " + path.string());
  return path;
}

}  // namespace facecap::core
