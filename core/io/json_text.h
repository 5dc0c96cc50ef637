#pragma once
// Parsing JSON text into nlohmann::json with facecap's errors: malformed text is a FormatError at
// the byte where parsing stopped, and anything else the parser rejects (a number literal that
// overflows a double, e.g. 1e999) is a FormatError naming the file. Every JSON reader uses this, so
// none lets a library exception escape (the fuzzers found one that did).
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace facecap::io {

nlohmann::json ParseJson(std::string_view text, const std::string& source_name);

}  // namespace facecap::io
