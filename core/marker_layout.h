#pragma once
// Which markers a session uses, what MPEG-4 feature point each sits on and what role it plays.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace facecap::core {

enum class MarkerRole {
  kReference,  // rigid with the skull (ears, forehead): defines the head frame
  kFacial,     // moves with the face: carries the FAPs
  kOther,      // anything else (body markers, props)
};

const char* ToString(MarkerRole role);
// Parses "reference" | "facial" | "other"; nullopt otherwise.
std::optional<MarkerRole> ParseMarkerRole(const std::string& text);

struct MarkerDefinition {
  std::string name;
  std::string feature_point;  // MPEG-4 feature point such as "8.1"; empty when none
  MarkerRole role = MarkerRole::kOther;
  // Position on the neutral face in the MPEG-4 head frame (mm), when the layout provides one.
  std::optional<Eigen::Vector3d> neutral_mm;
  std::string description;
};

class MarkerLayout {
 public:
  std::string name;
  std::vector<MarkerDefinition> markers;

  int size() const { return static_cast<int>(markers.size()); }
  int Find(const std::string& marker_name) const;  // -1 when absent
  int FindFeaturePoint(const std::string& feature_point) const;  // -1 when absent
  std::vector<int> IndicesWithRole(MarkerRole role) const;
  std::vector<std::string> Names() const;

  // JSON file: {"name": ..., "markers": [{"name", "feature_point", "role", "neutral_mm": [x,y,z],
  // "description"}]}. Throws FormatError naming the file and the bad entry.
  static MarkerLayout Load(const std::filesystem::path& path);
  static MarkerLayout FromJsonText(const std::string& text, const std::string& source_name);
  std::string ToJsonText() const;
};

}  // namespace facecap::core
