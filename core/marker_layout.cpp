#include "core/marker_layout.h"

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/json_text.h"

namespace facecap::core {

const char* ToString(MarkerRole role) {
  switch (role) {
    case MarkerRole::kReference: return "reference";
    case MarkerRole::kFacial: return "facial";
    case MarkerRole::kOther: return "other";
  }
  return "other";
}

std::optional<MarkerRole> ParseMarkerRole(const std::string& text) {
  if (text == "reference") return MarkerRole::kReference;
  if (text == "facial") return MarkerRole::kFacial;
  if (text == "other") return MarkerRole::kOther;
  return std::nullopt;
}

int MarkerLayout::Find(const std::string& marker_name) const {
  for (int i = 0; i < size(); ++i)
    if (markers[i].name == marker_name) return i;
  return -1;
}

int MarkerLayout::FindFeaturePoint(const std::string& feature_point) const {
  for (int i = 0; i < size(); ++i)
    if (markers[i].feature_point == feature_point) return i;
  return -1;
}

std::vector<int> MarkerLayout::IndicesWithRole(MarkerRole role) const {
  std::vector<int> indices;
  for (int i = 0; i < size(); ++i)
    if (markers[i].role == role) indices.push_back(i);
  return indices;
}

std::vector<std::string> MarkerLayout::Names() const {
  std::vector<std::string> names;
  for (const auto& marker : markers) names.push_back(marker.name);
  return names;
}

namespace {

MarkerLayout LayoutFromJson(const nlohmann::json& json, const std::string& source_name);

}  // namespace

MarkerLayout MarkerLayout::FromJsonText(const std::string& text, const std::string& source_name) {
  const nlohmann::json json = io::ParseJson(text, source_name);
  try {
    return LayoutFromJson(json, source_name);
  } catch (const nlohmann::json::exception& error) {
    // A field of the wrong JSON type (e.g. a number where a string belongs).
    throw FormatError(source_name, {}, std::string("a marker layout: ") + error.what());
  }
}

namespace {

MarkerLayout LayoutFromJson(const nlohmann::json& json, const std::string& source_name) {
  auto fail = [&](const std::string& expected) -> FormatError {
    return FormatError(source_name, {}, expected);
  };
  if (!json.is_object() || !json.contains("markers") || !json["markers"].is_array())
    throw fail("a JSON object with a \"markers\" array");
  MarkerLayout layout;
  layout.name = json.value("name", "");
  int index = 0;
  for (const auto& entry : json["markers"]) {
    const std::string where = "markers[" + std::to_string(index++) + "]";
    if (!entry.is_object() || !entry.contains("name") || !entry["name"].is_string())
      throw fail(where + " to be an object with a string \"name\"");
    MarkerDefinition marker;
    marker.name = entry["name"].get<std::string>();
    if (marker.name.empty()) throw fail(where + ".name to be non-empty");
    if (layout.Find(marker.name) >= 0) throw fail(where + ".name \"" + marker.name + "\" to be unique");
    marker.feature_point = entry.value("feature_point", "");
    marker.description = entry.value("description", "");
    const std::string role = entry.value("role", "other");
    auto parsed = ParseMarkerRole(role);
    if (!parsed) throw fail(where + ".role = \"" + role + "\" to be reference, facial or other");
    marker.role = *parsed;
    if (entry.contains("neutral_mm")) {
      const auto& xyz = entry["neutral_mm"];
      if (!xyz.is_array() || xyz.size() != 3 || !xyz[0].is_number() || !xyz[1].is_number() ||
          !xyz[2].is_number())
        throw fail(where + ".neutral_mm to be an array of 3 numbers");
      marker.neutral_mm = Eigen::Vector3d(xyz[0].get<double>(), xyz[1].get<double>(), xyz[2].get<double>());
    }
    layout.markers.push_back(std::move(marker));
  }
  return layout;
}

}  // namespace

MarkerLayout MarkerLayout::Load(const std::filesystem::path& path) {
  return FromJsonText(io::ReadFileBytes(path), path.string());  // refuses FIFOs and devices
}

std::string MarkerLayout::ToJsonText() const {
  nlohmann::json json;
  json["name"] = name;
  json["markers"] = nlohmann::json::array();
  for (const auto& marker : markers) {
    nlohmann::json entry{{"name", marker.name}, {"role", ToString(marker.role)}};
    if (!marker.feature_point.empty()) entry["feature_point"] = marker.feature_point;
    if (marker.neutral_mm)
      entry["neutral_mm"] = {marker.neutral_mm->x(), marker.neutral_mm->y(), marker.neutral_mm->z()};
    if (!marker.description.empty()) entry["description"] = marker.description;
    json["markers"].push_back(entry);
  }
  return json.dump(2) + "\n";
}

}  // namespace facecap::core
