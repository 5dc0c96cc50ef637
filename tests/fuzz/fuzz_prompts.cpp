// libFuzzer target: a prompts file (data/prompts/*.tsv) through core::ParsePrompts. What is
// accepted must keep the rules the format promises (unique ids without blanks, non-empty text
// without tabs); nothing but facecap::Error may escape.
#include <cstdint>
#include <set>
#include <string>

#include "core/error.h"
#include "core/speech/prompts.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto prompts =
        facecap::core::ParsePrompts(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.tsv");
    std::set<std::string> ids;
    for (const auto& prompt : prompts) {
      if (prompt.id.empty() || prompt.text.empty()) __builtin_trap();
      if (prompt.id.find_first_of(" \t") != std::string::npos || prompt.text.find('\t') != std::string::npos)
        __builtin_trap();
      if (!ids.insert(prompt.id).second) __builtin_trap();
    }
  } catch (const facecap::Error&) {
  }
  return 0;
}
