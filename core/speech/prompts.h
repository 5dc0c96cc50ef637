#pragma once
// The Swedish prompt sentences the actor reads (data/prompts/sv_sentences.tsv by default).
//
// File format: UTF-8 text, one prompt per line as `id<TAB>text`; blank lines and lines starting
// with '#' are ignored; a UTF-8 BOM and LF, CRLF or CR line ends are accepted.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace facecap::core {

struct Prompt {
  std::string id;    // e.g. "s001"; unique within a file
  std::string text;  // UTF-8, one sentence
};

// Prompts in file order. Throws IoError when the file cannot be read, FormatError naming the file
// and 1-based line for a line without a TAB, an empty id or text, an id with blanks, invalid
// UTF-8, or an id already used (the message names the earlier line).
std::vector<Prompt> LoadPrompts(const std::filesystem::path& path);
// The same rules on text in memory; `source_name` names it in errors.
std::vector<Prompt> ParsePrompts(std::string_view text, const std::string& source_name);

// LoadPrompts(DataFile("prompts/sv_sentences.tsv")): the 75+ sentences written for facecap.
std::vector<Prompt> DefaultPrompts();

}  // namespace facecap::core
