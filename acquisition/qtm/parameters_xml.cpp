#include "acquisition/qtm/parameters_xml.h"

#include <tinyxml2.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>

#include "acquisition/qtm/protocol.h"

namespace facecap::acq::qtm {
namespace {

// A thin layer over XMLPrinter so the element tree reads like the XML it writes.
class Xml {
 public:
  void Open(const char* name) { printer_.OpenElement(name); }
  void Close() { printer_.CloseElement(); }
  void Attr(const char* name, const char* value) { printer_.PushAttribute(name, value); }
  void Text(const char* name, const std::string& value) {
    printer_.OpenElement(name);
    printer_.PushText(value.c_str());
    printer_.CloseElement();
  }
  void Text(const char* name, long long value) { Text(name, std::to_string(value)); }
  void Bool(const char* name, bool value) { Text(name, std::string(value ? "True" : "False")); }
  // Current/Min/Max triples the camera block is full of.
  void Range(const char* name, int current, int min, int max) {
    Open(name);
    Text("Current", current);
    Text("Min", min);
    Text("Max", max);
    Close();
  }
  std::string str() const { return printer_.CStr(); }

 private:
  tinyxml2::XMLPrinter printer_;
};

std::string Fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

void WriteProcessingActions(Xml& x, const char* name, bool realtime) {
  // Realtime actions have no 2D tracking, twin merge, spline fill or exports (the SDK skips
  // them for that block and fails if they are missing in the other two).
  x.Open(name);
  x.Bool("PreProcessing2D", true);
  x.Text("Tracking", std::string("3D"));
  if (!realtime) {
    x.Bool("TwinSystemMerge", false);
    x.Bool("SplineFill", false);
  }
  x.Bool("AIM", true);
  x.Bool("Track6DOF", false);
  x.Bool("ForceData", false);
  x.Bool("GazeVector", false);
  if (!realtime) {
    x.Bool("ExportTSV", false);
    x.Bool("ExportC3D", false);
    x.Bool("ExportMatlabFile", false);
    x.Bool("ExportAviFile", false);
  }
  x.Close();
}

void WriteCamera(Xml& x, int id, int count, long long frequency) {
  x.Open("Camera");
  x.Text("ID", id);
  x.Text("Model", std::string("Miqus M3"));
  x.Bool("Underwater", false);
  x.Bool("Supports_HW_Sync", true);
  x.Text("Serial", 30000 + id);
  x.Text("Mode", std::string("Marker"));
  x.Text("Video_Frequency", frequency);
  x.Range("Video_Exposure", 1000, 5, 39940);
  x.Range("Video_Flash_Time", 0, 0, 2000);
  x.Range("Marker_Exposure", 400, 5, 1000);
  x.Range("Marker_Threshold", 17, 5, 900);
  // Cameras on a 2 m ring around the actor, 1.5 m up, each looking at the centre.
  const double angle = 2.0 * std::numbers::pi * (id - 1) / std::max(1, count);
  x.Open("Position");
  x.Text("X", std::llround(2000.0 * std::cos(angle)));
  x.Text("Y", std::llround(2000.0 * std::sin(angle)));
  x.Text("Z", 1500);
  const double c = std::cos(angle + std::numbers::pi), s = std::sin(angle + std::numbers::pi);
  const double rot[3][3] = {{c, -s, 0}, {s, c, 0}, {0, 0, 1}};
  for (int col = 0; col < 3; ++col)
    for (int row = 0; row < 3; ++row) {
      const std::string tag = "Rot_" + std::to_string(row + 1) + "_" + std::to_string(col + 1);
      x.Text(tag.c_str(), Fixed(rot[row][col], 6));
    }
  x.Close();
  x.Text("Orientation", 0);
  x.Open("Marker_Res");
  x.Text("Width", 1824 * 64);
  x.Text("Height", 1088 * 64);
  x.Close();
  x.Open("Video_Res");
  x.Text("Width", 1824);
  x.Text("Height", 1088);
  x.Close();
  for (const char* fov : {"Marker_FOV", "Video_FOV"}) {
    x.Open(fov);
    x.Text("Left", 0);
    x.Text("Top", 0);
    x.Text("Right", 1823);
    x.Text("Bottom", 1087);
    x.Close();
  }
  x.Close();
}

void WriteGeneral(Xml& x, const StreamDescription& d, const ParametersXmlOptions& options) {
  const long long frequency = std::llround(d.rate_hz);
  x.Open("General");
  x.Text("Frequency", frequency);
  x.Text("Capture_Time", Fixed(options.capture_time_s, 3));
  x.Bool("Start_On_External_Trigger", false);
  x.Bool("Start_On_Trigger_NO", false);
  x.Bool("Start_On_Trigger_NC", false);
  x.Bool("Start_On_Trigger_Software", false);
  x.Open("External_Time_Base");
  x.Bool("Enabled", false);
  x.Text("Signal_Source", std::string("Control port"));
  x.Text("Signal_Mode", std::string("Periodic"));
  x.Text("Frequency_Multiplier", 1);
  x.Text("Frequency_Divisor", 1);
  x.Text("Frequency_Tolerance", 1000);
  x.Text("Nominal_Frequency", std::string("None"));
  x.Text("Signal_Edge", std::string("Negative"));
  x.Text("Signal_Shutter_Delay", 0);
  x.Text("Non_Periodic_Timeout", Fixed(1.0, 3));
  x.Close();
  // Every Data packet carries SMPTE timecode (component 17), so the parameters say so.
  x.Open("External_Timestamp");
  x.Bool("Enabled", options.timecode_fps > 0);
  x.Text("Type", std::string("SMPTE"));
  x.Text("Frequency", options.timecode_fps > 0 ? options.timecode_fps : 30);
  x.Close();
  WriteProcessingActions(x, "Processing_Actions", false);
  WriteProcessingActions(x, "RealTime_Processing_Actions", true);
  WriteProcessingActions(x, "Reprocessing_Actions", false);
  x.Open("EulerAngles");
  x.Attr("First", "Roll");
  x.Attr("Second", "Pitch");
  x.Attr("Third", "Yaw");
  x.Close();
  for (int id = 1; id <= options.cameras; ++id) WriteCamera(x, id, options.cameras, frequency);
  x.Close();
}

void Write3d(Xml& x, const StreamDescription& d, const ParametersXmlOptions& options) {
  x.Open("The_3D");
  x.Text("AxisUpwards", options.axis_upwards);
  x.Text("CalibrationTime", options.calibration_time);
  x.Text("Labels", static_cast<long long>(d.marker_names.size()));
  for (std::size_t i = 0; i < d.marker_names.size(); ++i) {
    x.Open("Label");
    x.Text("Name", d.marker_names[i]);
    // Distinct decimal colours (0xBBGGRR as QTM stores them) so viewers can tell labels apart.
    const long long color = static_cast<long long>((i * 2654435761u) & 0xffffffu);
    x.Text("RGBColor", color);
    x.Text("Trajectory_Type", std::string("Measured"));
    x.Close();
  }
  x.Close();
}

void WriteAnalog(Xml& x, const StreamDescription& d) {
  std::map<std::uint32_t, std::vector<const StreamDescription::AnalogChannelInfo*>> devices;
  for (const auto& channel : d.analog) devices[channel.device_id].push_back(&channel);
  x.Open("Analog");
  for (const auto& [id, channels] : devices) {
    x.Open("Device");
    x.Text("Device_ID", static_cast<long long>(id));
    x.Text("Device_Name", "facecap analog " + std::to_string(id));
    x.Text("Channels", static_cast<long long>(channels.size()));
    x.Text("Frequency", std::llround(channels.front()->rate_hz));
    x.Open("Range");
    x.Text("Min", Fixed(-10.0, 6));
    x.Text("Max", Fixed(10.0, 6));
    x.Close();
    for (const auto* channel : channels) {
      x.Open("Channel");
      x.Text("Label", channel->name);
      x.Text("Unit", channel->unit.empty() ? std::string("V") : channel->unit);
      x.Close();
    }
    x.Close();
  }
  x.Close();
}

[[noreturn]] void Fail(const std::string& what) { throw ProtocolError("parameter XML: " + what, 0); }

const char* ChildText(const tinyxml2::XMLElement* parent, const char* name) {
  const tinyxml2::XMLElement* child = parent->FirstChildElement(name);
  if (child == nullptr) return nullptr;
  const char* text = child->GetText();
  return text != nullptr ? text : "";
}

long long ChildNumber(const tinyxml2::XMLElement* parent, const char* name, const char* where) {
  const char* text = ChildText(parent, name);
  if (text == nullptr) Fail(std::string(where) + " lacks <" + name + ">");
  char* end = nullptr;
  const long long value = std::strtoll(text, &end, 10);
  if (end == text || value < 0) Fail(std::string(where) + "/" + name + " = '" + text + "' is not a count");
  return value;
}

// A frequency in [kMinStreamRateHz, max_hz]: strtod reads "inf", "nan" and "1e300" too, and any
// of those would size a take's storage.
double ChildRate(const tinyxml2::XMLElement* parent, const std::string& where, double max_hz) {
  const char* text = ChildText(parent, "Frequency");
  if (text == nullptr) Fail(where + " lacks <Frequency>");
  char* end = nullptr;
  const double rate = std::strtod(text, &end);
  if (end == text || !std::isfinite(rate) || rate < kMinStreamRateHz || rate > max_hz)
    Fail(where + "/Frequency = '" + text + "' must be a rate in [" + Fixed(kMinStreamRateHz, 1) + ", " +
         Fixed(max_hz, 0) + "] Hz");
  return rate;
}

[[noreturn]] void FailTooManyLabels(const std::string& announced) {
  Fail("The_3D/Labels = " + announced + ": facecap records at most " + std::to_string(kMaxStreamMarkers) +
       " labelled markers (a C3D file holds no more); reduce the labels in QTM's AIM model or stream unlabelled "
       "(qtm://…?unlabelled=1)");
}

// A DOM costs about twenty bytes per byte of a label list: a list longer than a take can hold is
// refused from the text itself, before tinyxml2 builds one (naming the announced count when the
// text has one). Only a shortcut: the DOM walk below checks Labels against the elements.
void RefuseHugeLabelLists(std::string_view xml) {
  std::size_t elements = 0;
  for (std::size_t at = xml.find("<Label"); at != std::string_view::npos && elements <= kMaxStreamMarkers;
       at = xml.find("<Label", at + 6)) {
    const char next = at + 6 < xml.size() ? xml[at + 6] : '\0';
    if (next == '>' || next == '/' || std::isspace(static_cast<unsigned char>(next))) ++elements;
  }
  if (elements <= kMaxStreamMarkers) return;
  std::string announced = "more than " + std::to_string(kMaxStreamMarkers) + " <Label> elements";
  if (const std::size_t at = xml.find("<Labels>"); at != std::string_view::npos) {
    const std::size_t begin = at + 8;
    std::size_t end = begin;
    while (end < xml.size() && end - begin < 19 && std::isdigit(static_cast<unsigned char>(xml[end]))) ++end;
    if (end > begin) announced = std::string(xml.substr(begin, end - begin));
  }
  FailTooManyLabels(announced);
}

}  // namespace

ParameterSections ParameterSections::Parse(std::string_view list) {
  ParameterSections sections;
  bool any = false;
  std::size_t pos = 0;
  while (pos < list.size()) {
    while (pos < list.size() && std::isspace(static_cast<unsigned char>(list[pos]))) ++pos;
    std::size_t end = pos;
    while (end < list.size() && !std::isspace(static_cast<unsigned char>(list[end]))) ++end;
    if (end == pos) break;
    const std::string token = Lower(list.substr(pos, end - pos));
    any = true;
    if (token == "all") {
      sections.general = sections.the_3d = sections.analog = true;
    } else if (token == "general") {
      sections.general = true;
    } else if (token == "3d") {
      sections.the_3d = true;
    } else if (token == "analog") {
      sections.analog = true;
    } else if (token == "calibration") {
      sections.calibration = true;
    } else if (token != "6d" && token != "force" && token != "image" &&
               token != "gazevector" && token != "eyetracker" && token != "skeleton" && token != "skeleton:global") {
      throw ProtocolError("unknown parameter section '" + std::string(list.substr(pos, end - pos)) + "'", pos);
    }
    pos = end;
  }
  if (!any) throw ProtocolError("GetParameters needs at least one section", 0);
  return sections;
}

std::string MakeParametersXml(const StreamDescription& description, const ParameterSections& sections,
                              const ParametersXmlOptions& options) {
  Xml x;
  const std::string root = "QTM_Parameters_Ver_1." + std::to_string(options.version_minor);
  x.Open(root.c_str());
  if (sections.general) WriteGeneral(x, description, options);
  if (sections.the_3d) Write3d(x, description, options);
  if (sections.analog) WriteAnalog(x, description);
  x.Close();
  return x.str();
}

StreamDescription ParseParametersXml(std::string_view xml) {
  RefuseHugeLabelLists(xml);
  tinyxml2::XMLDocument doc;
  if (doc.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS)
    Fail(std::string("not well-formed (") + doc.ErrorName() + " at line " + std::to_string(doc.ErrorLineNum()) + ")");
  const tinyxml2::XMLElement* root = doc.RootElement();
  if (root == nullptr || std::string_view(root->Name()).rfind("QTM_Parameters", 0) != 0)
    Fail(std::string("root element is <") + (root ? root->Name() : "") + ">, expected <QTM_Parameters_Ver_1.xx>");

  StreamDescription d;
  if (const auto* general = root->FirstChildElement("General")) d.rate_hz = ChildRate(general, "General", kMaxStreamRateHz);
  if (const auto* the_3d = root->FirstChildElement("The_3D")) {
    const long long labels = ChildNumber(the_3d, "Labels", "The_3D");
    if (labels > static_cast<long long>(kMaxStreamMarkers)) FailTooManyLabels(std::to_string(labels));
    const tinyxml2::XMLElement* label = the_3d->FirstChildElement("Label");
    // Count by walking the elements, never by trusting Labels, so a huge number allocates nothing.
    for (long long i = 0; i < labels; ++i, label = label->NextSiblingElement("Label")) {
      if (label == nullptr)
        Fail("The_3D/Labels = " + std::to_string(labels) + " but only " + std::to_string(i) + " <Label> elements");
      const char* name = ChildText(label, "Name");
      if (name == nullptr) Fail("The_3D/Label " + std::to_string(i + 1) + " lacks <Name>");
      d.marker_names.emplace_back(name);
    }
  }
  if (const auto* analog = root->FirstChildElement("Analog")) {
    std::vector<std::uint32_t> ids;
    for (const auto* device = analog->FirstChildElement("Device"); device != nullptr;
         device = device->NextSiblingElement("Device")) {
      const long long raw_id = ChildNumber(device, "Device_ID", "Analog/Device");
      if (raw_id > 0xffffffffLL) Fail("Analog/Device/Device_ID = " + std::to_string(raw_id) + " does not fit 32 bits");
      const auto id = static_cast<std::uint32_t>(raw_id);
      const std::string where = "Analog/Device " + std::to_string(id);
      // Frames name their analog device by id: two devices with one id could not be told apart.
      if (std::find(ids.begin(), ids.end(), id) != ids.end()) Fail(where + " appears twice");
      ids.push_back(id);
      const long long channels = ChildNumber(device, "Channels", "Analog/Device");
      if (channels > static_cast<long long>(kMaxAnalogChannels) ||
          d.analog.size() + static_cast<std::size_t>(channels) > kMaxAnalogChannels)
        Fail(where + "/Channels = " + std::to_string(channels) + ": facecap records at most " +
             std::to_string(kMaxAnalogChannels) + " analog channels in all");
      const double rate = ChildRate(device, where, kMaxAnalogRateHz);
      long long seen = 0;
      for (const auto* ch = device->FirstChildElement("Channel"); ch != nullptr && seen <= channels;
           ch = ch->NextSiblingElement("Channel")) {
        StreamDescription::AnalogChannelInfo info;
        const char* label = ChildText(ch, "Label");
        const char* unit = ChildText(ch, "Unit");
        info.name = label ? label : "";
        info.unit = unit ? unit : "";
        info.rate_hz = rate;
        info.device_id = id;
        d.analog.push_back(std::move(info));
        ++seen;
      }
      if (seen != channels)
        Fail(where + " says Channels = " + std::to_string(channels) + " but has " +
             (seen > channels ? "more" : std::to_string(seen)) + " <Channel> elements");
    }
  }
  // What only the sections together say (analog samples per camera frame).
  if (d.rate_hz > 0)
    if (const std::string why = DescriptionProblem(d); !why.empty()) Fail(why);
  return d;
}

}  // namespace facecap::acq::qtm
