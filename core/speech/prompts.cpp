#include "core/speech/prompts.h"

#include <map>

#include <fmt/format.h>

#include "core/data_dir.h"
#include "core/error.h"
#include "core/io/file_util.h"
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
  return ParsePrompts(io::ReadFileBytes(file), file.string());  // refuses FIFOs and devices
}

std::vector<Prompt> ParsePrompts(std::string_view text, const std::string& path) {
  std::vector<Prompt> prompts;
  std::map<std::string, std::uint64_t> first_line;  // id → line it was defined on
  io::LineReader lines(text);
  std::string_view view;
  while (lines.Next(view)) {
    const std::uint64_t number = lines.line_number();
    std::string line(view);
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
  return prompts;
}

std::vector<Prompt> DefaultPrompts() { return LoadPrompts(DataFile("prompts/sv_sentences.tsv")); }

}  // namespace facecap::core
