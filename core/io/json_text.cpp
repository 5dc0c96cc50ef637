#include "core/io/json_text.h"

#include "core/error.h"

namespace facecap::io {

nlohmann::json ParseJson(std::string_view text, const std::string& source_name) {
  try {
    return nlohmann::json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& error) {
    throw FormatError::AtByte(source_name, error.byte, std::string("valid JSON: ") + error.what());
  } catch (const nlohmann::json::exception& error) {
    throw FormatError(source_name, {}, std::string("valid JSON with numbers a double can hold: ") + error.what());
  }
}

}  // namespace facecap::io
