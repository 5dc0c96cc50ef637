// C3D reader/writer: round trips in both storages, large counts (> 65535 frames, > 255 markers), a second
// decoder written from the standard (c3d_test_files.h), DEC/MIPS encodings made from our output.
// Corrupt input is in c3d_hostile_test.
#include <cmath>
#include <cstring>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/c3d.h"
#include "tests/core/c3d_builder.h"
#include "tests/core/c3d_test_files.h"
#include "tests/test_support.h"

namespace facecap::io {
namespace {

using core::Take;
using Storage = C3dWriteOptions::Storage;
using test::Bytes;
using test::DecodeC3d;
using test::MakeFullC3dTake;
using test::RawFile;
using test::RawRecord;

// Rewrites an Intel file of ours as DEC (VAX floats) or MIPS (big-endian), field by field.
std::string Convert(const std::string& intel, bool mips) {
  const RawFile raw = DecodeC3d(intel);
  std::string out = intel;
  auto i16 = [&](std::size_t at) {
    if (mips) std::swap(out[at], out[at + 1]);
  };
  auto f32 = [&](std::size_t at) {
    if (mips) {
      std::swap(out[at], out[at + 3]);
      std::swap(out[at + 1], out[at + 2]);
      return;
    }
    float v;
    std::memcpy(&v, &intel[at], 4);
    v *= 4.0f;  // VAX bias
    char b[4];
    std::memcpy(b, &v, 4);
    const char vax[4] = {b[2], b[3], b[0], b[1]};
    std::memcpy(&out[at], vax, 4);
  };
  for (int k : {2, 3, 4, 5, 6, 9, 10, 148, 149, 150, 151}) i16(2 * (k - 1));
  for (int k : {7, 11}) f32(2 * (k - 1));
  for (int e = 0; e < 18; ++e) f32(304 + 4 * e);
  out[raw.parameter_start + 3] = static_cast<char>(mips ? 86 : 85);
  for (const auto& r : raw.records) {
    i16(r.offset_at);
    for (std::size_t e = 0; e < r.elements; ++e) {
      if (r.type == 2) i16(r.data_at + 2 * e);
      if (r.type == 4) f32(r.data_at + 4 * e);
    }
  }
  const std::size_t data_at = 512 * (raw.Word(9) - 1);
  const bool is_float = raw.Float(12) < 0;
  for (std::size_t at = data_at; at + (is_float ? 4 : 2) <= out.size(); at += is_float ? 4 : 2) {
    if (is_float) f32(at);
    else i16(at);
  }
  return out;
}

// --- Comparisons -----------------------------------------------------------------------------
void ExpectSamePoints(const Take& a, const Take& b, float tolerance) {
  ASSERT_EQ(a.frame_count(), b.frame_count());
  ASSERT_EQ(a.marker_count(), b.marker_count());
  for (std::int64_t f = 0; f < a.frame_count(); ++f)
    for (int m = 0; m < a.marker_count(); ++m) {
      ASSERT_EQ(a.IsPresent(f, m), b.IsPresent(f, m)) << f << " " << m;
      if (!a.IsPresent(f, m)) {
        EXPECT_EQ(b.residuals(f, m), -1.0f);
        EXPECT_EQ(b.flags(f, m), 0);
        continue;
      }
      for (int c = 0; c < 3; ++c) {
        if (tolerance == 0.0f) ASSERT_EQ(a.Position(f, m)[c], b.Position(f, m)[c]) << f << " " << m;
        else ASSERT_NEAR(a.Position(f, m)[c], b.Position(f, m)[c], tolerance) << f << " " << m;
      }
      ASSERT_EQ(a.camera_masks(f, m), b.camera_masks(f, m));
      ASSERT_EQ(b.flags(f, m), core::kMeasured);
    }
}

void ExpectSameResiduals(const Take& a, const Take& b, float tolerance) {
  for (std::int64_t f = 0; f < a.frame_count(); ++f)
    for (int m = 0; m < a.marker_count(); ++m)
      if (a.IsPresent(f, m)) {
        ASSERT_NEAR(a.residuals(f, m), b.residuals(f, m), tolerance) << f << " " << m;
      }
}

void ExpectSameExtras(const Take& a, const Take& b) {
  ASSERT_EQ(a.extra_groups.size(), b.extra_groups.size());
  for (std::size_t g = 0; g < a.extra_groups.size(); ++g) {
    const auto &x = a.extra_groups[g], &y = b.extra_groups[g];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.description, y.description);
    EXPECT_EQ(x.locked, y.locked);
    ASSERT_EQ(x.parameters.size(), y.parameters.size()) << x.name;
    for (std::size_t p = 0; p < x.parameters.size(); ++p) {
      EXPECT_EQ(x.parameters[p].name, y.parameters[p].name);
      EXPECT_EQ(x.parameters[p].description, y.parameters[p].description);
      EXPECT_EQ(x.parameters[p].type, y.parameters[p].type);
      EXPECT_EQ(x.parameters[p].dimensions, y.parameters[p].dimensions);
      EXPECT_EQ(x.parameters[p].data, y.parameters[p].data);
      EXPECT_EQ(x.parameters[p].locked, y.parameters[p].locked);
    }
  }
}

float PointScale(const Take& take) { return std::abs(std::stof(take.metadata.at("c3d.point_scale"))); }

// --- Round trips -----------------------------------------------------------------------------
TEST(C3d, FloatRoundTripIsExact) {
  auto rng = test::Rng(1);
  const Take take = MakeFullC3dTake(rng, 57, 12);
  const std::string bytes = SerializeC3d(take);
  const Take back = ParseC3d(Bytes(bytes), "float.c3d");
  ExpectSamePoints(take, back, 0.0f);
  ExpectSameResiduals(take, back, PointScale(back) / 2 * 1.001f);
  EXPECT_EQ(back.marker_names, take.marker_names);
  EXPECT_EQ(back.marker_descriptions, take.marker_descriptions);
  EXPECT_EQ(back.first_frame, 11);
  EXPECT_EQ(back.rate_hz, 100.0);
  EXPECT_EQ(back.point_unit, "mm");
  ASSERT_EQ(back.analog.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_EQ(back.analog[c].name, take.analog[c].name);
    EXPECT_EQ(back.analog[c].unit, take.analog[c].unit);
    EXPECT_EQ(back.analog[c].description, take.analog[c].description);
    EXPECT_EQ(back.analog[c].rate_hz, 400.0);
    EXPECT_EQ(back.analog[c].samples, take.analog[c].samples);  // bit-exact
  }
  ASSERT_EQ(back.events.size(), 3u);
  for (std::size_t e = 0; e < 3; ++e) {
    EXPECT_EQ(back.events[e].name, take.events[e].name);
    EXPECT_EQ(back.events[e].context, take.events[e].context);
    EXPECT_EQ(back.events[e].description, take.events[e].description);
    EXPECT_NEAR(back.events[e].time_s, take.events[e].time_s, 1e-5);
  }
  ExpectSameExtras(take, back);
  EXPECT_EQ(back.metadata.at("manufacturer.company"), "facecap test");
  EXPECT_EQ(back.metadata.at("c3d.storage"), "float");
  // A second generation is byte-identical: nothing drifts.
  EXPECT_EQ(SerializeC3d(back), bytes);
}

TEST(C3d, Int16RoundTripIsWithinQuantisation) {
  auto rng = test::Rng(2);
  Take take = MakeFullC3dTake(rng, 40, 7);
  // A channel that came from an int16 file (whole counts × scale) must keep its integers exactly.
  core::AnalogChannel& counts = take.analog[1];
  counts.scale = 0.5;
  counts.offset = 2048;
  std::uniform_int_distribution<int> raw(0, 4095);
  for (float& v : counts.samples) v = static_cast<float>((raw(rng) - 2048) * 0.5);
  C3dWriteOptions options;
  options.storage = Storage::kInt16;
  const Take back = ParseC3d(Bytes(SerializeC3d(take, options)), "int16.c3d");
  const float scale = PointScale(back);
  EXPECT_EQ(back.metadata.at("c3d.storage"), "int16");
  EXPECT_NEAR(scale, 900.0f / 32000.0f, 0.01f);
  ExpectSamePoints(take, back, scale / 2 + 1e-4f);
  ExpectSameResiduals(take, back, scale / 2 + 1e-4f);
  EXPECT_EQ(back.analog[1].samples, counts.samples);
  EXPECT_EQ(back.analog[1].scale, 0.5);
  EXPECT_EQ(back.analog[1].offset, 2048.0);
  for (std::size_t s = 0; s < take.analog[0].samples.size(); ++s)
    ASSERT_NEAR(back.analog[0].samples[s], take.analog[0].samples[s], back.analog[0].scale / 2 + 1e-6);
  // A fixed scale that cannot hold the coordinates is refused, not wrapped.
  options.point_scale = 0.01;
  EXPECT_THROW(SerializeC3d(take, options), Error);
}

TEST(C3d, MoreThan65535Frames) {
  auto rng = test::Rng(3);
  Take take = MakeFullC3dTake(rng, 70000, 2, 0);
  take.first_frame = 3;
  const std::string bytes = SerializeC3d(take);
  const RawFile raw = DecodeC3d(bytes);
  EXPECT_EQ(raw.Word(4), 3);
  EXPECT_EQ(raw.Word(5), 65535);  // saturated; TRIAL carries the range
  const RawRecord* end = raw.Find("TRIAL", "ACTUAL_END_FIELD");
  ASSERT_NE(end, nullptr);
  EXPECT_EQ(static_cast<std::uint16_t>(raw.I16(end->data_at)) | (raw.I16(end->data_at + 2) << 16), 70002);
  const Take back = ParseC3d(Bytes(bytes), "long.c3d");
  EXPECT_EQ(back.first_frame, 3);
  ExpectSamePoints(take, back, 0.0f);
  // Without TRIAL (group renamed), POINT:LONG_FRAMES still gives the count.
  std::string no_trial = bytes;
  for (const auto& [id, name] : raw.groups)
    if (name == "TRIAL") {
      for (const auto& r : raw.records)
        if (r.group_id == -id) no_trial[r.at + 2] = 'X';
    }
  const Take long_frames = ParseC3d(Bytes(no_trial), "long.c3d");
  EXPECT_EQ(long_frames.frame_count(), 70000);
}

TEST(C3d, MoreThan255MarkersUseLabels2) {
  auto rng = test::Rng(4);
  const Take take = MakeFullC3dTake(rng, 3, 300, 1, 1);
  const std::string bytes = SerializeC3d(take);
  const RawFile raw = DecodeC3d(bytes);
  const RawRecord* labels = raw.Find("POINT", "LABELS");
  const RawRecord* labels2 = raw.Find("POINT", "LABELS2");
  ASSERT_NE(labels, nullptr);
  ASSERT_NE(labels2, nullptr);
  EXPECT_EQ(labels->elements / static_cast<std::uint8_t>(raw.bytes[labels->data_at - 2]), 255u);
  EXPECT_EQ(raw.String(*labels2, 0, static_cast<std::uint8_t>(raw.bytes[labels2->data_at - 2])), "Marker_255");
  const Take back = ParseC3d(Bytes(bytes), "many.c3d");
  EXPECT_EQ(back.marker_names, take.marker_names);
  EXPECT_EQ(back.marker_descriptions, take.marker_descriptions);
  ExpectSamePoints(take, back, 0.0f);
}

// The second reading path: header words, parameter records and frame 1 decoded by the test.
TEST(C3d, IndependentDecoderReadsOurOutput) {
  auto rng = test::Rng(5);
  Take take = MakeFullC3dTake(rng, 5, 4, 2, 2);
  take.SetMissing(0, 2);
  for (Storage storage : {Storage::kFloat, Storage::kInt16}) {
    C3dWriteOptions options;
    options.storage = storage;
    const std::string bytes = SerializeC3d(take, options);
    const RawFile raw = DecodeC3d(bytes);
    const bool is_float = storage == Storage::kFloat;
    EXPECT_EQ(raw.Word(2), 4);
    EXPECT_EQ(raw.Word(3), 4);  // 2 channels × 2 samples
    EXPECT_EQ(raw.Word(4), 11);
    EXPECT_EQ(raw.Word(5), 15);
    EXPECT_EQ(raw.Word(10), 2);
    EXPECT_EQ(raw.Float(20), 100.0f);
    EXPECT_EQ(raw.Word(150), 0x3039);
    EXPECT_EQ(raw.Word(151), 3);
    EXPECT_NEAR(raw.Float(304), 0.25f + 0.1f, 1e-6);  // absolute: (11 − 1) / 100 s later
    EXPECT_EQ(raw.bytes.substr(396, 4), "Jaw ");
    const float scale = raw.Float(12);
    EXPECT_EQ(scale < 0, is_float);
    const RawRecord* used = raw.Find("POINT", "USED");
    const RawRecord* data_start = raw.Find("POINT", "DATA_START");
    const RawRecord* point_scale = raw.Find("POINT", "SCALE");
    ASSERT_TRUE(used && data_start && point_scale && raw.Find("ANALOG", "GEN_SCALE") && raw.Find("EVENT", "TIMES"));
    EXPECT_EQ(raw.I16(used->data_at), 4);
    EXPECT_EQ(raw.I16(data_start->data_at), raw.Word(9));
    EXPECT_EQ(raw.Word(9), 2 + static_cast<std::uint8_t>(raw.bytes[raw.parameter_start + 2]));
    EXPECT_EQ(raw.Float(point_scale->data_at), scale);
    const std::size_t word = is_float ? 4 : 2;
    const std::size_t frame0 = 512 * (raw.Word(9) - 1);
    auto value = [&](std::size_t i) { return is_float ? raw.Float(frame0 + 4 * i) : static_cast<float>(raw.I16(frame0 + 2 * i)); };
    for (int m = 0; m < 4; ++m) {
      const float w = value(4 * m + 3);
      if (!take.IsPresent(0, m)) {  // missing (marker 2 at least): W = −1, coordinates 0
        EXPECT_EQ(w, -1.0f);
        EXPECT_EQ(value(4 * m), 0.0f);
        continue;
      }
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(value(4 * m + c) * (is_float ? 1.0f : scale), take.Position(0, m)[c], is_float ? 0.0f : scale / 2 + 1e-4f);
      EXPECT_EQ((static_cast<int>(w) >> 8) & 0x7f, take.camera_masks(0, m));
      EXPECT_NEAR((static_cast<int>(w) & 0xff) * std::abs(scale), take.residuals(0, m), std::abs(scale) / 2 + 1e-5f);
    }
    // First analog sample of channel 1: (raw − OFFSET) × GEN_SCALE × SCALE.
    const RawRecord* scales = raw.Find("ANALOG", "SCALE");
    const RawRecord* offsets = raw.Find("ANALOG", "OFFSET");
    const float gen = raw.Float(raw.Find("ANALOG", "GEN_SCALE")->data_at);
    const float analog = (value(16) - raw.I16(offsets->data_at)) * gen * raw.Float(scales->data_at);
    EXPECT_NEAR(analog, take.analog[0].samples[0], is_float ? 0.0f : raw.Float(scales->data_at));
    EXPECT_EQ(bytes.size() % 512, 0u);
    EXPECT_GE(bytes.size(), frame0 + 5 * word * (16 + 4));
  }
}

TEST(C3d, DecAndMipsEncodingsDecodeToTheSameValues) {
  auto rng = test::Rng(6);
  const Take take = MakeFullC3dTake(rng, 9, 5);
  for (Storage storage : {Storage::kFloat, Storage::kInt16}) {
    C3dWriteOptions options;
    options.storage = storage;
    const std::string intel = SerializeC3d(take, options);
    const Take reference = ParseC3d(Bytes(intel), "intel.c3d");
    for (bool mips : {false, true}) {
      const Take other = ParseC3d(Bytes(Convert(intel, mips)), mips ? "mips.c3d" : "dec.c3d");
      EXPECT_EQ(other.metadata.at("c3d.processor"), mips ? "MIPS" : "DEC");
      ExpectSamePoints(reference, other, 0.0f);
      ExpectSameResiduals(reference, other, 0.0f);
      EXPECT_EQ(other.marker_names, reference.marker_names);
      ASSERT_EQ(other.analog.size(), reference.analog.size());
      for (std::size_t c = 0; c < other.analog.size(); ++c) EXPECT_EQ(other.analog[c].samples, reference.analog[c].samples);
      ASSERT_EQ(other.events.size(), 3u);
      EXPECT_EQ(other.events[1].time_s, reference.events[1].time_s);
      ExpectSameExtras(reference, other);
    }
  }
}

TEST(C3d, HeaderEventsAreTheFallbackAndHoldAtMost18) {
  auto rng = test::Rng(7);
  Take take = MakeFullC3dTake(rng, 10, 2, 0);
  take.events.clear();
  for (int e = 0; e < 20; ++e) take.events.push_back({"Ev" + std::to_string(e), 0.01 * e, "", ""});
  const std::string bytes = SerializeC3d(take);
  const RawFile raw = DecodeC3d(bytes);
  EXPECT_EQ(raw.Word(151), 18);
  EXPECT_EQ(ParseC3d(Bytes(bytes), "ev.c3d").events.size(), 20u);
  // Rename the EVENT group: the reader falls back to the header table (4-character labels).
  std::string header_only = bytes;
  for (const auto& [id, name] : raw.groups)
    if (name == "EVENT")
      for (const auto& r : raw.records)
        if (r.group_id == -id) header_only[r.at + 2] = 'X';
  const Take back = ParseC3d(Bytes(header_only), "ev.c3d");
  ASSERT_EQ(back.events.size(), 18u);
  EXPECT_EQ(back.events[12].name, "Ev12");
  EXPECT_NEAR(back.events[12].time_s, 0.12, 1e-6);
}

// --- Options and writer preconditions ------------------------------------------------------------
TEST(C3d, OptionsCheckNamesTheField) {
  C3dWriteOptions options;
  EXPECT_NO_THROW(options.Check());
  options.point_scale = -1.0;
  try {
    options.Check();
    ADD_FAILURE();
  } catch (const OptionsError& error) {
    EXPECT_NE(std::string(error.what()).find("point_scale = -1 must be >= 0"), std::string::npos) << error.what();
  }
  options.point_scale = std::nan("");
  EXPECT_THROW(options.Check(), OptionsError);
  options = {};
  options.storage = static_cast<Storage>(7);
  EXPECT_THROW(options.Check(), OptionsError);
  auto rng = test::Rng(11);
  EXPECT_THROW(SerializeC3d(MakeFullC3dTake(rng, 2, 1), options), OptionsError);
}

TEST(C3d, WriterRefusesWhatC3dCannotHold) {
  auto rng = test::Rng(12);
  auto expect_error = [](const Take& take, const std::string& words) {
    try {
      SerializeC3d(take);
      ADD_FAILURE() << words;
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(words), std::string::npos) << error.what();
    }
  };
  Take take = MakeFullC3dTake(rng, 10, 2, 2, 4);
  for (auto& channel : take.analog) channel.rate_hz = 250.0;
  expect_error(take, "not a multiple of the frame rate");
  take = MakeFullC3dTake(rng, 10, 2, 2, 4);
  take.analog[1].rate_hz = 200.0;
  expect_error(take, "share one rate");
  take = MakeFullC3dTake(rng, 10, 2, 2, 4);
  take.analog[0].samples.pop_back();
  expect_error(take, "need 40");
  take = MakeFullC3dTake(rng, 10, 2, 2, 4);
  take.first_frame = 0;
  expect_error(take, "first_frame");
  take.first_frame = 1;
  take.rate_hz = 0;
  expect_error(take, "frame rate");
}

TEST(C3d, SniffAndFiles) {
  auto rng = test::Rng(13);
  const Take take = MakeFullC3dTake(rng, 4, 3);
  const std::string bytes = SerializeC3d(take);
  EXPECT_TRUE(SniffC3d(Bytes(bytes.substr(0, 4096))));
  EXPECT_FALSE(SniffC3d(Bytes(std::string("PathFileType\t4\t(X/Y/Z)\n"))));
  EXPECT_FALSE(SniffC3d(Bytes(std::string())));
  // Praat's chronological TextGrid starts with '"P' = {34, 0x50}: text, not a C3D header.
  std::string chrono = "\"Praat chronological TextGrid text file\"\n0 3.5   ! Time domain.\n";
  while (chrono.size() < 4096) chrono += "1 0.1 0.2\n\"a\"\n";
  EXPECT_FALSE(SniffC3d(Bytes(chrono)));
  std::string far_parameters = bytes.substr(0, 4096);  // parameters beyond the head (as TESTBPI)
  far_parameters[0] = 11;
  EXPECT_TRUE(SniffC3d(Bytes(far_parameters)));
  test::TempDir dir;
  WriteC3d(take, dir / "take.c3d");
  ExpectSamePoints(take, ReadC3d(dir / "take.c3d"), 0.0f);
  EXPECT_THROW(ReadC3d(dir / "absent.c3d"), IoError);
  test::WriteText(dir / "short.c3d", "abc");
  try {
    ReadC3d(dir / "short.c3d");
    ADD_FAILURE();
  } catch (const FormatError& error) {
    EXPECT_NE(std::string(error.what()).find("short.c3d"), std::string::npos);
  }
}

TEST(C3d, EmptyTakeRoundTrips) {
  Take take({}, 0, 60.0);
  const Take back = ParseC3d(Bytes(SerializeC3d(take)), "empty.c3d");
  EXPECT_EQ(back.frame_count(), 0);
  EXPECT_EQ(back.marker_count(), 0);
  EXPECT_EQ(back.rate_hz, 60.0);
}

}  // namespace
}  // namespace facecap::io

namespace facecap::test {
namespace {

// The writer rounds residual bytes inline (c3d_write.cpp, ResidualByte): the same bytes as
// std::lround at the halves, just below them, at the top of the range and past it. POINT:SCALE
// comes out 1 (largest residual 255), so each residual read back is its byte.
TEST(C3dWrite, ResidualBytesRoundAsLround) {
  const std::vector<float> residuals = {0.0f, 0.25f, 0.5f, std::nextafter(0.5f, 0.0f), 1.5f, 2.5f, 7.49999f,
                                        std::nextafter(128.5f, 0.0f), 128.5f, 254.5f, std::nextafter(254.5f, 0.0f), 255.0f};
  std::vector<std::string> names;
  for (std::size_t m = 0; m < residuals.size(); ++m) names.push_back("M" + std::to_string(m));
  core::Take take(names, 2, 100.0);
  take.positions.setConstant(10.0f);
  take.camera_masks.setZero();
  take.flags.setConstant(core::kMeasured);
  for (int f = 0; f < 2; ++f)
    for (std::size_t m = 0; m < residuals.size(); ++m) take.residuals(f, static_cast<Eigen::Index>(m)) = residuals[m];
  const std::string bytes = io::SerializeC3d(take);
  const core::Take back =
      io::ParseC3d(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), "residuals.c3d");
  ASSERT_EQ(back.residuals.cols(), static_cast<Eigen::Index>(residuals.size()));
  for (int f = 0; f < 2; ++f)
    for (std::size_t m = 0; m < residuals.size(); ++m)
      EXPECT_EQ(back.residuals(f, static_cast<Eigen::Index>(m)), static_cast<float>(std::lround(residuals[m])))
          << "residual " << residuals[m] << " frame " << f;
}

}  // namespace
}  // namespace facecap::test
