#include "viewer/session_document.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/json_text.h"
#include "core/io/file_util.h"
#include "prep/pipeline.h"

namespace facecap::viewer {

namespace fs = std::filesystem;

void CheckFormatVersion(const std::string& json_text, const fs::path& file, int supported) {
  const nlohmann::json json = io::ParseJson(json_text, file.string());
  if (!json.is_object()) throw FormatError(file.string(), {}, "a JSON object");
  if (const auto it = json.find("version"); it != json.end()) {
    if (!it->is_number_integer()) throw FormatError(file.string(), {}, "an integer \"version\"");
    const int version = it->get<int>();
    if (version > supported)
      throw Error(fmt::format("{} has format version {}, newer than this facecap-studio reads ({}): it was written by a "
                              "newer facecap; update facecap to open it. Nothing was changed.",
                              file.string(), version, supported));
  }
}

std::unique_ptr<SessionDocument> SessionDocument::Open(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw IoError(fmt::format("{} is not a folder", dir.string()));
  const fs::path session_json = dir / "session.json";
  if (!fs::exists(session_json))
    throw IoError(fmt::format("{} has no session.json: open a session folder (facecap simulate or facecap record "
                              "make one)",
                              dir.string()));
  CheckFormatVersion(io::ReadFileBytes(session_json), session_json, kSessionFormatVersion);
  prep::SessionContext context = prep::LoadSessionContext(fs::absolute(dir).lexically_normal());

  const bool had_catalog = fs::exists(dir / acq::kCatalogFileName);
  acq::Catalog catalog = acq::Catalog::Open(context.session_dir);
  std::unique_ptr<SessionDocument> document(new SessionDocument(std::move(context), std::move(catalog)));
  bool missing_rows = !had_catalog;
  if (!missing_rows && fs::is_directory(dir / "takes")) {
    for (const auto& entry : fs::directory_iterator(dir / "takes"))
      if (entry.is_directory() && fs::exists(entry.path() / "take.json") &&
          !document->catalog_.FindTake(entry.path().filename().string())) {
        missing_rows = true;
        break;
      }
  }
  if (missing_rows) document->problems_ = document->catalog_.Rebuild().problems;
  return document;
}

}  // namespace facecap::viewer
