// C3D files written by other programs (c3d.org samples, Qualisys QTM, BTK's broken-file set).
// Skips when the real-data folder is absent. Values asserted here were checked by inspection and,
// for the broken files, against BTK's own test expectations.
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

using core::Take;

std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Same shape and values; `tolerance` 0 means bit-identical.
void ExpectSameData(const Take& a, const Take& b, float tolerance, const std::string& what, bool masks = true) {
  ASSERT_EQ(a.frame_count(), b.frame_count()) << what;
  ASSERT_EQ(a.marker_count(), b.marker_count()) << what;
  EXPECT_EQ(a.marker_names, b.marker_names) << what;
  EXPECT_EQ(a.first_frame, b.first_frame) << what;
  EXPECT_EQ(a.rate_hz, b.rate_hz) << what;
  for (std::int64_t f = 0; f < a.frame_count(); ++f)
    for (int m = 0; m < a.marker_count(); ++m) {
      ASSERT_EQ(a.IsPresent(f, m), b.IsPresent(f, m)) << what << " frame " << f << " marker " << m;
      if (!a.IsPresent(f, m)) continue;
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(a.Position(f, m)[c], b.Position(f, m)[c], tolerance) << what;
      if (masks) {
        ASSERT_EQ(a.camera_masks(f, m), b.camera_masks(f, m)) << what;
      }
      ASSERT_NEAR(a.residuals(f, m), b.residuals(f, m), tolerance) << what;
    }
  ASSERT_EQ(a.analog.size(), b.analog.size()) << what;
  for (std::size_t c = 0; c < a.analog.size(); ++c) {
    EXPECT_EQ(a.analog[c].name, b.analog[c].name) << what;
    EXPECT_EQ(a.analog[c].rate_hz, b.analog[c].rate_hz) << what;
    ASSERT_EQ(a.analog[c].samples.size(), b.analog[c].samples.size()) << what;
    for (std::size_t s = 0; s < a.analog[c].samples.size(); ++s)
      ASSERT_NEAR(a.analog[c].samples[s], b.analog[c].samples[s], tolerance * std::abs(a.analog[c].scale)) << what;
  }
}

// The stored integer behind an analog value: value / scale + offset.
double Raw(const core::AnalogChannel& channel, std::size_t sample) {
  return channel.samples[sample] / channel.scale + channel.offset;
}

TEST(C3dReal, Sample01SixEncodingsAgree) {
  FACECAP_REAL_FILE(dir, "c3d/c3d.org/sample01");
  std::vector<Take> takes;
  for (const char* name : {"Eb015pi.c3d", "Eb015pr.c3d", "Eb015si.c3d", "Eb015sr.c3d", "Eb015vi.c3d", "Eb015vr.c3d"})
    takes.push_back(ReadC3d(dir / name));
  EXPECT_EQ(takes[0].metadata.at("c3d.processor"), "Intel");
  EXPECT_EQ(takes[2].metadata.at("c3d.processor"), "MIPS");
  EXPECT_EQ(takes[4].metadata.at("c3d.processor"), "DEC");
  EXPECT_EQ(takes[1].metadata.at("c3d.storage"), "float");
  for (std::size_t i = 0; i < takes.size(); ++i) {
    const Take& take = takes[i];
    SCOPED_TRACE(i);
    EXPECT_EQ(take.marker_count(), 26);
    EXPECT_EQ(take.frame_count(), 450);
    EXPECT_EQ(take.rate_hz, 50.0);
    ASSERT_EQ(take.analog.size(), 16u);
    EXPECT_EQ(take.analog[0].rate_hz, 200.0);
    // "Frame 11" is the file's 1-based frame 11 (first_frame = 1), i.e. row 10.
    EXPECT_NEAR(take.Position(10, 0).x(), 250.833, 1e-3);
    EXPECT_NEAR(take.Position(10, 0).y(), 225.833, 1e-3);
    EXPECT_NEAR(take.Position(10, 0).z(), 36.167, 1e-3);
    // 2111, 2048, 2077 are the stored counts of FX1, FY1, FZ1 at frame 11's first analog sample
    // (OFFSET 2048); the values are (count − 2048) × SCALE.
    const std::size_t sample = 10 * 4;
    EXPECT_EQ(take.analog[0].name, "FX1");
    EXPECT_NEAR(Raw(take.analog[0], sample), 2111.0, 1e-3);
    EXPECT_NEAR(Raw(take.analog[1], sample), 2048.0, 1e-3);
    EXPECT_NEAR(Raw(take.analog[2], sample), 2077.0, 1e-3);
    EXPECT_NEAR(take.analog[0].samples[sample], 63 * -0.43, 1e-4);
    EXPECT_NEAR(take.analog[2].samples[sample], 29 * -0.744, 1e-4);
    // Residual and camera mask from W, in the int and the real files alike.
    EXPECT_EQ(take.camera_masks(10, 0), 62);
    EXPECT_NEAR(take.residuals(10, 0), 1.75, 1e-4);
    ASSERT_EQ(take.events.size(), 3u);
    EXPECT_EQ(take.events[0].name, "RIC");
    EXPECT_NEAR(take.events[0].time_s, 2.72, 1e-5);
    EXPECT_EQ(take.events[2].name, "RTO");
    EXPECT_NEAR(take.events[2].time_s, 7.32, 1e-5);
    // FORCE_PLATFORM and the other uninterpreted groups are kept.
    EXPECT_TRUE(std::any_of(take.extra_groups.begin(), take.extra_groups.end(),
                            [](const auto& g) { return g.name == "FORCE_PLATFORM"; }));
    // int and real files hold the same trial: same values to well under a count (1/12 mm).
    ExpectSameData(takes[i % 2], take, 0.0f, "same storage");
    ExpectSameData(takes[0], take, 1e-3f, "int vs real");
  }
}

// sample02's six files are not bit-identical conversions of one another (checked sample by
// sample): pc_int = sgi_int, pc_real = Dec_real = sgi_real, DEC_INT has the real files' positions
// but 96 camera masks one higher, and the int files differ from the real ones by one count (of
// POINT:SCALE 0.2812 mm) in 58 samples. Analog and residuals agree everywhere.
TEST(C3dReal, Sample02EncodingsAgree) {
  FACECAP_REAL_FILE(dir, "c3d/c3d.org/sample02");
  const Take pc_int = ReadC3d(dir / "pc_int.c3d");
  const Take pc_real = ReadC3d(dir / "pc_real.c3d");
  EXPECT_EQ(pc_int.marker_count(), 36);
  EXPECT_EQ(pc_int.frame_count(), 89);
  EXPECT_EQ(pc_int.rate_hz, 50.0);
  EXPECT_EQ(pc_int.analog.size(), 16u);
  ASSERT_EQ(pc_int.events.size(), 9u);
  EXPECT_EQ(pc_int.events[1].name, "STRT");
  EXPECT_NEAR(pc_int.events[1].time_s, 0.68, 1e-5);
  ExpectSameData(pc_int, ReadC3d(dir / "sgi_int.c3d"), 0.0f, "sgi_int");
  ExpectSameData(pc_real, ReadC3d(dir / "Dec_real.c3d"), 0.0f, "Dec_real");
  ExpectSameData(pc_real, ReadC3d(dir / "sgi_real.c3d"), 0.0f, "sgi_real");
  ExpectSameData(pc_real, ReadC3d(dir / "DEC_INT.C3D"), 1e-4f, "DEC_INT", false);
  ExpectSameData(pc_int, pc_real, 0.2813f, "int vs real");
  for (const char* name : {"DEC_INT.C3D", "Dec_real.c3d", "pc_real.c3d", "sgi_int.c3d", "sgi_real.c3d"}) {
    const Take take = ReadC3d(dir / name);
    // DEC_INT.C3D's header lists only the first 8 of the 9 events.
    ASSERT_GE(take.events.size(), 8u) << name;
    for (std::size_t e = 0; e < take.events.size(); ++e) {
      EXPECT_EQ(take.events[e].name, pc_int.events[e].name) << name;
      EXPECT_NEAR(take.events[e].time_s, pc_int.events[e].time_s, 1e-5) << name;
    }
  }
}

TEST(C3dReal, Sample08HeaderPointersAreFollowed) {
  FACECAP_REAL_FILE(dir, "c3d/c3d.org/sample08");
  FACECAP_REAL_FILE(eb015, "c3d/c3d.org/sample01/Eb015pi.c3d");
  const Take reference = ReadC3d(eb015);
  for (const char* name : {"TESTAPI.c3d", "TESTBPI.c3d", "TESTCPI.c3d", "TESTDPI.c3d"}) {
    const Take take = ReadC3d(dir / name);
    ExpectSameData(reference, take, 0.0f, name);
    EXPECT_NEAR(take.Position(10, 0).x(), 250.833, 1e-3) << name;
  }
}

TEST(C3dReal, MyCube) {
  FACECAP_REAL_FILE(path, "c3d/c3d.org/MyCube.c3d");
  const Take take = ReadC3d(path);
  EXPECT_EQ(take.marker_count(), 14);
  EXPECT_EQ(take.frame_count(), 1);
  EXPECT_EQ(take.marker_names[0], "PBLeiden01_1");
  EXPECT_EQ(take.marker_names[13], "CC3");
  EXPECT_NEAR(take.Position(0, 0).x(), 56.4155, 1e-3);
  EXPECT_TRUE(take.analog.empty());
}

TEST(C3dReal, QualisysQtmFile) {
  FACECAP_REAL_FILE(path, "c3d/qtm/Qualisys.c3d");
  const Take take = ReadC3d(path);
  EXPECT_EQ(take.marker_count(), 55);
  std::set<std::string> names(take.marker_names.begin(), take.marker_names.end());
  EXPECT_EQ(names.size(), 55u);  // all labelled, all distinct
  EXPECT_EQ(take.marker_names[0], "L_IAS");
  EXPECT_EQ(take.marker_names[54], "R_SAJ");
  EXPECT_EQ(take.frame_count(), 340);
  EXPECT_EQ(take.first_frame, 705);
  EXPECT_EQ(take.rate_hz, 200.0);
  EXPECT_EQ(take.metadata.at("c3d.storage"), "float");
  EXPECT_EQ(take.metadata.at("manufacturer.company"), "Qualisys");
  ASSERT_EQ(take.analog.size(), 69u);
  for (const auto& channel : take.analog) {
    EXPECT_EQ(channel.rate_hz, 2000.0);
    EXPECT_EQ(channel.samples.size(), 3400u);
  }
  EXPECT_EQ(take.analog[0].name, "FP1_FX");
  EXPECT_EQ(take.analog[0].unit, "V");
  EXPECT_EQ(take.analog[40].name, "EMG 1");
  EXPECT_NEAR(take.analog[40].scale, 1e-6, 1e-12);
  EXPECT_NEAR(take.Position(0, 0).x(), -220.1226, 1e-3);
  EXPECT_NEAR(take.Position(0, 0).z(), 846.3361, 1e-3);
  // QTM's EVENT:TIMES count from the capture start; 704 frames at 200 Hz (3.52 s) precede row 0.
  const std::vector<std::pair<std::string, double>> events = {{"LHS", 0.070}, {"RTO", 0.165}, {"RHS", 0.530}, {"LTO", 0.640},
                                                             {"LHS", 1.015}, {"RTO", 1.130}, {"RHS", 1.510}};
  ASSERT_EQ(take.events.size(), events.size());
  for (std::size_t e = 0; e < events.size(); ++e) {
    EXPECT_EQ(take.events[e].name, events[e].first);
    EXPECT_NEAR(take.events[e].time_s, events[e].second, 1e-5);
  }
  const auto plates = std::find_if(take.extra_groups.begin(), take.extra_groups.end(),
                                   [](const auto& g) { return g.name == "FORCE_PLATFORM"; });
  ASSERT_NE(plates, take.extra_groups.end());
  EXPECT_EQ(plates->parameters[0].name, "USED");

  // Read → write → read keeps everything, force plates included.
  const Take back = ParseC3d(Bytes(SerializeC3d(take)), "qualisys-again.c3d");
  ExpectSameData(take, back, 0.0f, "positions");  // residual tolerance below
  EXPECT_EQ(back.events.size(), take.events.size());
  for (std::size_t e = 0; e < events.size(); ++e) EXPECT_NEAR(back.events[e].time_s, take.events[e].time_s, 1e-5);
  // Group order may change (leftovers of POINT/MANUFACTURER travel with those groups); content not.
  ASSERT_EQ(back.extra_groups.size(), take.extra_groups.size());
  for (const auto& group : take.extra_groups) {
    const auto again = std::find_if(back.extra_groups.begin(), back.extra_groups.end(),
                                    [&](const auto& g) { return g.name == group.name; });
    ASSERT_NE(again, back.extra_groups.end()) << group.name;
    ASSERT_EQ(again->parameters.size(), group.parameters.size()) << group.name;
    for (std::size_t p = 0; p < group.parameters.size(); ++p) {
      EXPECT_EQ(again->parameters[p].name, group.parameters[p].name);
      EXPECT_EQ(again->parameters[p].type, group.parameters[p].type);
      EXPECT_EQ(again->parameters[p].data, group.parameters[p].data);
      EXPECT_EQ(again->parameters[p].dimensions, group.parameters[p].dimensions);
      EXPECT_EQ(again->parameters[p].description, group.parameters[p].description);
    }
  }
  for (std::size_t c = 0; c < take.analog.size(); ++c) {
    EXPECT_EQ(back.analog[c].unit, take.analog[c].unit);
    EXPECT_EQ(back.analog[c].samples, take.analog[c].samples);
  }
  EXPECT_EQ(back.metadata.at("manufacturer.software"), take.metadata.at("manufacturer.software"));
}

TEST(C3dReal, QtmForcePlateType3) {
  FACECAP_REAL_FILE(path, "c3d/qtm/FP_Type3.c3d");
  const Take take = ReadC3d(path);
  EXPECT_EQ(take.marker_count(), 34);
  EXPECT_EQ(take.rate_hz, 250.0);
  EXPECT_EQ(take.frame_count(), 2);
  EXPECT_EQ(take.first_frame, 1166);
  ASSERT_EQ(take.analog.size(), 16u);
  EXPECT_EQ(take.analog[0].rate_hz, 1000.0);
  EXPECT_EQ(take.analog[0].samples.size(), 8u);
  const Take back = ParseC3d(Bytes(SerializeC3d(take)), "fp3-again.c3d");
  ExpectSameData(take, back, 0.0f, "round trip");
}

// BTK's broken-file set: a clear FormatError where nothing sensible can be read, otherwise the
// documented recovery (records past the declared parameter block count are read up to the data
// start; an unusable POINT:DATA_START falls back to header word 9), with BTK's expected values.
TEST(C3dReal, BrokenFiles) {
  FACECAP_REAL_FILE(dir, "c3d/broken");
  for (const char* name : {"Empty.c3d"}) {
    try {
      ReadC3d(dir / name);
      ADD_FAILURE() << name << " accepted";
    } catch (const FormatError& error) {
      EXPECT_NE(std::string(error.what()).find(name), std::string::npos) << error.what();
      EXPECT_NE(std::string(error.what()).find("byte"), std::string::npos) << error.what();
    }
  }
  // Its header claims 12 parameter blocks but data start at block 12; the record chain runs into
  // the data (garbage record at byte 5771). Stopping the chain at the data start reads the trial,
  // and the decoded trajectory is smooth, which proves the data start right.
  const Take section = ReadC3d(dir / "bad_parameter_section.c3d");
  EXPECT_EQ(section.marker_count(), 45);
  EXPECT_EQ(section.frame_count(), 332);
  EXPECT_EQ(section.rate_hz, 120.0);
  EXPECT_EQ(section.analog.size(), 32u);
  ASSERT_EQ(section.events.size(), 7u);
  EXPECT_EQ(section.events[0].name, "LHS");
  EXPECT_NEAR(section.Position(0, 0).x(), -587.3705, 1e-3);
  for (std::int64_t f = 1; f < section.frame_count(); ++f)
    if (section.IsPresent(f, 0) && section.IsPresent(f - 1, 0)) {
      ASSERT_LT((section.Position(f, 0) - section.Position(f - 1, 0)).norm(), 20.0f) << f;
    }

  const Take offset = ReadC3d(dir / "badParameterOffset.c3d");
  EXPECT_EQ(offset.marker_count(), 41);
  EXPECT_EQ(offset.frame_count(), 111);
  EXPECT_EQ(offset.rate_hz, 250.0);
  EXPECT_TRUE(offset.analog.empty());
  EXPECT_TRUE(offset.events.empty());
  EXPECT_EQ(offset.marker_names[0], "Point    1");
  EXPECT_EQ(offset.marker_names[40], "Point   41");
  EXPECT_NEAR(offset.Position(0, 0).x(), 168.093002, 1e-4);
  EXPECT_NEAR(offset.Position(10, 29).y(), 731.903015, 1e-4);

  const Take overflow = ReadC3d(dir / "parameterOverflow.c3d");
  EXPECT_EQ(overflow.marker_count(), 142);
  EXPECT_EQ(overflow.frame_count(), 101);
  const auto analysis = std::find_if(overflow.extra_groups.begin(), overflow.extra_groups.end(),
                                     [](const auto& g) { return g.name == "ANALYSIS"; });
  ASSERT_NE(analysis, overflow.extra_groups.end());
  EXPECT_TRUE(std::any_of(analysis->parameters.begin(), analysis->parameters.end(),
                          [](const auto& p) { return p.name == "VALUES"; }));

  const Take dance = ReadC3d(dir / "data_start_zero_Dance.c3d");
  EXPECT_NEAR(dance.rate_hz, 65.05, 0.01);
  EXPECT_EQ(dance.marker_count(), 40);
  EXPECT_EQ(dance.frame_count(), 499);
  ASSERT_EQ(dance.analog.size(), 8u);
  EXPECT_EQ(dance.analog[0].samples.size(), 499u);
}

}  // namespace
}  // namespace facecap::io
