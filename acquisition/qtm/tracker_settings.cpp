// The emulated tracker's settings side: reading a client's <QTM_Settings> packet (what it asks to
// change) and writing the emulated cameras' calibration (`Calibrate`, `GetParameters Calibration`).
#include <tinyxml2.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "acquisition/qtm/tracker_internal.h"

namespace facecap::acq::qtm {
namespace {

std::string Trimmed(const char* text) {
  std::string out = text ? text : "";
  const auto first = out.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  return out.substr(first, out.find_last_not_of(" \t\r\n") - first + 1);
}

// Every leaf below `element` is unsupported except those `allowed` handles.
void CollectUnsupported(const tinyxml2::XMLElement* element, const std::string& path, std::vector<std::string>& out) {
  if (!element->FirstChildElement()) {
    out.push_back(path);
    return;
  }
  for (auto* child = element->FirstChildElement(); child; child = child->NextSiblingElement())
    CollectUnsupported(child, path + "/" + child->Name(), out);
}

}  // namespace

SettingsRequest ParseSettingsXml(std::string_view xml) {
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
    throw ProtocolError(std::string("settings XML does not parse: ") + doc.ErrorStr(), 0);
  const tinyxml2::XMLElement* root = doc.RootElement();
  if (!root || std::string(root->Name()) != "QTM_Settings")
    throw ProtocolError(std::string("settings XML has root <") + (root ? root->Name() : "") +
                            ">; QTM expects <QTM_Settings>",
                        0);
  SettingsRequest request;
  for (auto* section = root->FirstChildElement(); section; section = section->NextSiblingElement()) {
    const std::string name = section->Name();
    if (name == "General") {
      for (auto* item = section->FirstChildElement(); item; item = item->NextSiblingElement()) {
        const std::string item_name = item->Name();
        if (item_name == "Frequency") {
          char* end = nullptr;
          const std::string text = Trimmed(item->GetText());
          const double value = std::strtod(text.c_str(), &end);
          if (text.empty() || *end != '\0' || !std::isfinite(value)) {
            request.unsupported.push_back("General/Frequency = '" + text + "' (not a number)");
          } else {
            request.frequency_hz = value;
          }
        } else {
          CollectUnsupported(item, "General/" + item_name, request.unsupported);
        }
      }
    } else if (name == "The_3D") {
      for (auto* item = section->FirstChildElement(); item; item = item->NextSiblingElement()) {
        const std::string item_name = item->Name();
        if (item_name == "Label") {
          const auto* label = item->FirstChildElement("Name");
          request.labels.push_back(Trimmed(label ? label->GetText() : nullptr));
        } else if (item_name != "Labels") {  // the count is implied by the <Label> elements
          CollectUnsupported(item, "The_3D/" + item_name, request.unsupported);
        }
      }
    } else {
      CollectUnsupported(section, name, request.unsupported);
    }
  }
  return request;
}

std::string MakeCalibrationXml(int version_minor, int cameras, bool refine) {
  std::ostringstream x;
  const std::string root = "QTM_Parameters_Ver_1." + std::to_string(version_minor);
  x << "<" << root << ">\n";
  x << "<calibration calibrated=\"true\" source=\"facecap emulator\" created=\"2024-01-01 12:00:00\""
    << " qtm-version=\"2.x (facecap emulator)\" type=\"" << (refine ? "refine" : "regular") << "\""
    << (refine ? " refit-residual=\"0.5\"" : "")
    << " wandLength=\"601.0\" maximumFrames=\"1000\" shortArmEnd=\"75.0\" longArmEnd=\"300.0\" longArmMiddle=\"150.0\">\n";
  x << "  <results std-dev=\"0.2\" min-max-diff=\"0.5\"" << (refine ? " refit-residual=\"0.5\" consecutive=\"10\"" : "")
    << "/>\n  <cameras>\n";
  for (int id = 1; id <= cameras; ++id) {
    // The same 2 m ring, 1.5 m up, as GetParameters General describes.
    const double angle = 2.0 * std::numbers::pi * (id - 1) / std::max(1, cameras);
    const double c = std::cos(angle), s = std::sin(angle);
    x << "    <camera active=\"1\" calibrated=\"true\" message=\"\" point-count=\"5000\" avg-residual=\"0.2\""
      << " serial=\"" << 30000 + id << "\" model=\"Miqus M3\" viewrotation=\"0\">\n";
    for (const char* fov : {"fov_marker", "fov_marker_max", "fov_video", "fov_video_max"})
      x << "      <" << fov << " left=\"0\" top=\"0\" right=\"1823\" bottom=\"1087\"/>\n";
    x << "      <transform x=\"" << 2000.0 * c << "\" y=\"" << 2000.0 * s << "\" z=\"1500\" r11=\"" << c << "\" r12=\""
      << -s << "\" r13=\"0\" r21=\"" << s << "\" r22=\"" << c << "\" r23=\"0\" r31=\"0\" r32=\"0\" r33=\"1\"/>\n";
    x << "      <intrinsic focallength=\"8\" sensorMinU=\"0\" sensorMaxU=\"116735\" sensorMinV=\"0\" sensorMaxV=\"69631\""
      << " focalLengthU=\"90000\" focalLengthV=\"90000\" centerPointU=\"58368\" centerPointV=\"34816\" skew=\"0\""
      << " radialDistortion1=\"0\" radialDistortion2=\"0\" radialDistortion3=\"0\" tangentalDistortion1=\"0\""
      << " tangentalDistortion2=\"0\"/>\n    </camera>\n";
  }
  x << "  </cameras>\n</calibration>\n</" << root << ">\n";
  return x.str();
}

}  // namespace facecap::acq::qtm
