#include "core/io/output_paths.h"

#include <array>
#include <system_error>

#include "core/error.h"

namespace facecap::io {
namespace fs = std::filesystem;
namespace {

// What a session holds as recorded (or hand-made) data, relative to its folder. Everything else
// in a session folder (corpus.h5, exports, reports) is a derived product a command may write.
constexpr std::array<std::string_view, 4> kSessionFiles = {"session.json", "layout.json", "prompts.tsv",
                                                           "catalog.sqlite"};
constexpr std::array<std::string_view, 4> kSessionFolders = {"takes", "audio", "labels", "truth"};

// Absolute, with symbolic links of the existing part resolved, so that two spellings of one path
// compare equal.
fs::path Resolved(const fs::path& path) {
  std::error_code ec;
  fs::path resolved = fs::weakly_canonical(fs::absolute(path), ec);
  return ec ? fs::absolute(path).lexically_normal() : resolved;
}

bool SameFile(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);  // also hard links
  return Resolved(a) == Resolved(b);
}

// Is `inner` the same as or inside `outer`?
bool IsWithin(const fs::path& inner, const fs::path& outer) {
  const fs::path relative = Resolved(inner).lexically_relative(Resolved(outer));
  return !relative.empty() && *relative.begin() != "..";
}

[[noreturn]] void Refuse(const OutputCheck& check, const fs::path& out, const std::string& why) {
  throw OptionsError(check.option + " " + out.string() + ": " + why);
}

void CheckNotSessionData(const fs::path& out, const OutputCheck& check) {
  if (const auto reason = SessionDataReason(out))
    Refuse(check, out, "is " + *reason + "; facecap never writes its outputs there — choose another path");
}

bool IsNonEmptyFolder(const fs::path& folder) {
  std::error_code ec;
  return fs::is_directory(folder, ec) && !fs::is_empty(folder, ec);
}

}  // namespace

bool IsSessionFolder(const fs::path& folder) {
  std::error_code ec;
  return fs::is_regular_file(folder / "session.json", ec);
}

std::optional<std::string> SessionDataReason(const fs::path& path) {
  const fs::path resolved = Resolved(path);
  // The outermost session folder decides: a session's own folders may hold files named
  // session.json too (the simulator's truth/session.json), which make no session of their own.
  std::vector<fs::path> folders;
  for (fs::path folder = resolved; !folder.empty(); folder = folder.parent_path()) {
    folders.push_back(folder);
    if (folder == folder.root_path()) break;
  }
  for (auto it = folders.rbegin(); it != folders.rend(); ++it) {
    const fs::path& folder = *it;
    if (!IsSessionFolder(folder)) continue;
    const fs::path relative = resolved.lexically_relative(folder);
    if (relative.empty() || relative == ".") return "the session folder " + folder.string() + " itself";
    const std::string first = relative.begin()->string();
    for (const std::string_view name : kSessionFolders)
      if (first == name) return "recorded data of session " + folder.string() + " (" + first + "/)";
    for (const std::string_view name : kSessionFiles)
      if (first.rfind(name, 0) == 0)  // also catalog.sqlite-wal, -shm
        return "recorded data of session " + folder.string() + " (" + first + ")";
    return std::nullopt;  // a derived product inside the session
  }
  return std::nullopt;
}

void CheckOutputFile(const fs::path& out, const OutputCheck& check) {
  std::error_code ec;
  if (out.empty()) Refuse(check, out, "is empty; expected a file path");
  if (fs::is_directory(out, ec)) Refuse(check, out, "is a folder; expected a file");
  for (const fs::path& input : check.inputs)
    if (SameFile(out, input)) Refuse(check, out, "is also an input of this command; write to another file");
  CheckNotSessionData(out, check);
  if (fs::exists(fs::symlink_status(out, ec)) && !check.force)
    Refuse(check, out, "already exists; pass --force to replace it");
  if (fs::exists(out, ec) && !fs::is_regular_file(out, ec))
    Refuse(check, out, "exists and is not a regular file (a FIFO or device?); facecap replaces only files");
}

void CheckOutputFolder(const fs::path& out, const OutputCheck& check) {
  std::error_code ec;
  if (out.empty()) Refuse(check, out, "is empty; expected a folder");
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) Refuse(check, out, "is a file; expected a folder");
  for (const fs::path& input : check.inputs)
    if (IsWithin(input, out))
      Refuse(check, out, "holds " + input.string() + ", an input of this command; write to another folder");
  CheckNotSessionData(out, check);
  if (IsNonEmptyFolder(out) && !check.force)
    Refuse(check, out, "already exists and is not empty; pass --force to replace what this command writes in it");
}

}  // namespace facecap::io
