#pragma once
// QTM's parameter XML (the reply to `GetParameters General 3D Analog` / `All`): written by the
// emulated tracker so the official SDKs accept it, read back by QtmClient.
//
// Written layout (what the SDK's General/3D/Analog parsers require, none of their mandatory nodes
// left out): root <QTM_Parameters_Ver_1.xx>; <General> with Frequency, Capture_Time, the four
// Start_On_* triggers, a complete External_Time_Base, External_Timestamp, the three
// *Processing_Actions blocks, EulerAngles and one complete <Camera> per emulated camera;
// <The_3D> with AxisUpwards, CalibrationTime, Labels = N and N <Label><Name/><RGBColor/></Label>;
// <Analog> with one <Device> (Device_ID, Device_Name, Channels, Frequency, Range, <Channel>
// Label/Unit…) per group of channels sharing a device id.
#include <string>
#include <string_view>

#include "acquisition/marker_source.h"

namespace facecap::acq::qtm {

// Which sections a GetParameters command asked for.
struct ParameterSections {
  bool general = false, the_3d = false, analog = false;
  bool calibration = false;  // answered by the tracker with its calibration XML, not by MakeParametersXml
  // "General 3D Analog", "All", "Calibration", … (case-insensitive). Sections the emulator has no
  // data for (6D, Force, Image, GazeVector, EyeTracker, Skeleton[:global]) are accepted and
  // produce nothing, as QTM does without such data. Throws ProtocolError for an unknown name or
  // an empty list.
  static ParameterSections Parse(std::string_view list);
};

struct ParametersXmlOptions {
  int version_minor = 28;        // root element QTM_Parameters_Ver_1.<minor>
  double capture_time_s = 10.0;  // General/Capture_Time
  int cameras = 5;               // General/Camera elements
  std::string axis_upwards = "+Z";
  std::string calibration_time = "2024-01-01 12:00:00";
  // General/External_Timestamp: Enabled with this SMPTE frequency when > 0 (the stream carries
  // SMPTE timecode at this rate), else disabled.
  int timecode_fps = 30;
};

// The XML for `sections`. Frequencies are written as whole numbers (as QTM does; the SDK reads
// them with atoi), so a fractional rate is rounded.
std::string MakeParametersXml(const StreamDescription& description, const ParameterSections& sections,
                              const ParametersXmlOptions& options = {});

// Reads rate (General/Frequency), labels (The_3D) and analog channels (Analog) from QTM's XML;
// sections that are absent leave their fields empty. Throws ProtocolError (offset 0) with a
// message naming the broken element for malformed XML, a wrong root, Labels = N with fewer than
// N <Label> elements, or a device whose Channels does not match its <Channel> elements; and for
// what facecap cannot record (acquisition/marker_source.h's limits): a frequency that is not a
// finite rate in range (General up to kMaxStreamRateHz, a device up to kMaxAnalogRateHz, and at
// most kMaxAnalogSamplesPerFrame per camera frame), more than kMaxStreamMarkers labels, more than
// kMaxAnalogChannels channels, or two devices with one Device_ID.
StreamDescription ParseParametersXml(std::string_view xml);

}  // namespace facecap::acq::qtm
