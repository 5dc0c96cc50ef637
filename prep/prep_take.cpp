#include "prep/prep_take.h"

namespace facecap::prep {

void PrepTake::AddHistory(const std::string& stage, nlohmann::json details) {
  if (!details.is_object()) details = nlohmann::json::object();
  details["stage"] = stage;
  if (!take_json.contains("history") || !take_json["history"].is_array()) take_json["history"] = nlohmann::json::array();
  take_json["history"].push_back(std::move(details));
}

}  // namespace facecap::prep
