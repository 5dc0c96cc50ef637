#include "core/speech/prompts.h"

#include <fstream>
#include <map>

#include <fmt/format.h>

#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/text_encoding.h"

namespace facecap::core {
namespace {

std::string Trim(const std::string& text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

}  // namespace

std::vector<Prompt> LoadPrompts(const std::filesystem::path& file) {
  const std::string path = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw IoError("cannot open prompt file " + path);
  std::vector<Prompt> prompts;
  std::map<std::string, std::uint64_t> first_line;  // id → line it was defined on
  std::string line;
  for (std::uint64_t number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    if (Trim(line).empty() || line.front() == '#') continue;
    if (!io::IsValidUtf8(line)) throw FormatError::AtLine(path, number, "not valid UTF-8 (save the file as UTF-8)");
    const auto tab = line.find('\t');
    if (tab == std::string::npos) {
      throw FormatError::AtLine(path, number, "expected `id<TAB>text`, found no TAB");
    }
    Prompt prompt{Trim(line.substr(0, tab)), Trim(line.substr(tab + 1))};
    if (prompt.id.empty()) throw FormatError::AtLine(path, number, "empty prompt id before the TAB");
    if (prompt.id.find_first_of(" \t") != std::string::npos) {
      throw FormatError::AtLine(path, number, fmt::format("prompt id \"{}\" contains blanks", prompt.id));
    }
    if (prompt.text.empty()) throw FormatError::AtLine(path, number, fmt::format("prompt \"{}\" has no text", prompt.id));
    if (prompt.text.find('\t') != std::string::npos) {
      throw FormatError::AtLine(path, number, fmt::format("prompt \"{}\": more than one TAB on the line", prompt.id));
    }
    const auto [it, inserted] = first_line.emplace(prompt.id, number);
    if (!inserted) {
      throw FormatError::AtLine(path, number,
                                fmt::format("duplicate prompt id \"{}\" (first used on line {})", prompt.id, it->second));
    }
    prompts.push_back(std::move(prompt));
  }
  if (in.bad()) throw IoError("error reading prompt file " + path);
  return prompts;
}

std::vector<Prompt> DefaultPrompts() { return LoadPrompts(DataFile("prompts/sv_sentences.tsv")); }

}  // namespace facecap::core
