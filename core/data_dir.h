#pragma once
// Where the shipped data files (`data/`: marker layouts, FAP maps, viseme tables, prompts) are.
#include <filesystem>
#include <string>

namespace facecap::core {

// $FACECAP_DATA_DIR when set; else the source tree's data/ folder recorded at build time; else
// `<executable dir>/../share/facecap/data`. Throws IoError naming every place it looked when
// none exists.
std::filesystem::path DataDir();

// DataDir() / relative, checked to exist; throws IoError naming the full path otherwise.
std::filesystem::path DataFile(const std::string& relative);

}  // namespace facecap::core
