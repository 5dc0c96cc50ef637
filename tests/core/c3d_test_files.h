#pragma once
// Test files for the C3D tests: a take with every field C3D can hold, and an independent decoder
// of our Intel output written from the standard alone (so the tests do not trust the parser they
// test). Header-only: the round-trip and the hostile-input tests both use them.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/take.h"

namespace facecap::test {

// A take with every field C3D can hold: gaps, residuals, masks, analog, events, descriptions,
// an extra group, manufacturer metadata.
inline core::Take MakeFullC3dTake(std::mt19937_64& rng, std::int64_t frames, int markers, int channels = 3, int per_frame = 4) {
  std::vector<std::string> names;
  for (int m = 0; m < markers; ++m) names.push_back("Marker_" + std::to_string(m));
  core::Take take(names, frames, 100.0);
  take.first_frame = 11;
  for (int m = 0; m < markers; ++m) take.marker_descriptions.push_back(m % 3 ? "lip " + std::to_string(m) : "");
  std::uniform_real_distribution<float> coordinate(-900.0f, 900.0f), residual(0.0f, 2.5f);
  std::uniform_int_distribution<int> mask(0, 127);
  std::bernoulli_distribution missing(0.1);
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < markers; ++m) {
      if (missing(rng)) continue;
      take.Position(f, m) = Eigen::Vector3f(coordinate(rng), coordinate(rng), coordinate(rng));
      take.residuals(f, m) = residual(rng);
      take.camera_masks(f, m) = static_cast<std::uint8_t>(mask(rng));
      take.flags(f, m) = core::kMeasured;
    }
  std::normal_distribution<float> volts(0.0f, 1.0f);
  for (int c = 0; c < channels; ++c) {
    core::AnalogChannel channel;
    channel.name = "EMG " + std::to_string(c + 1);
    channel.unit = c == 0 ? "V" : "mV";
    channel.description = "channel " + std::to_string(c);
    channel.rate_hz = 100.0 * per_frame;
    for (std::int64_t s = 0; s < frames * per_frame; ++s) channel.samples.push_back(volts(rng));
    take.analog.push_back(channel);
  }
  take.events = {{"Jaw open", 0.25, "General", "first"}, {"Smile", 1.5, "Left", ""}, {"Blink", 0.0, "Right", "b"}};
  core::ParameterGroup plates{"FORCE_PLATFORM", "force plates", true, {}};
  plates.parameters.push_back({"USED", "count", 2, {}, {2, 0}, false});
  plates.parameters.push_back({"ORIGIN", "", 4, {3, 1}, std::vector<std::uint8_t>(12, 0x40), true});
  plates.parameters.push_back({"TYPES", "", -1, {3, 2}, {'a', 'b', ' ', 'c', 'd', 'e'}, false});
  take.extra_groups.push_back(plates);
  take.metadata["manufacturer.company"] = "facecap test";
  return take;
}

// --- An independent decoder, written from the standard and nothing else ---------------------
struct RawRecord {
  std::size_t at = 0, offset_at = 0, data_at = 0, elements = 0;
  int group_id = 0;  // negative for groups
  std::int8_t type = 0;
  std::string name;
};
struct RawFile {
  std::string bytes;
  std::vector<RawRecord> records;
  std::map<int, std::string> groups;
  std::size_t parameter_start = 0;
  std::uint16_t Word(int k) const {
    return static_cast<std::uint16_t>(static_cast<std::uint8_t>(bytes[2 * (k - 1)]) |
                                      (static_cast<std::uint8_t>(bytes[2 * (k - 1) + 1]) << 8));
  }
  float Float(std::size_t at) const {
    float v;
    std::memcpy(&v, &bytes[at], 4);
    return v;
  }
  std::int16_t I16(std::size_t at) const {
    std::int16_t v;
    std::memcpy(&v, &bytes[at], 2);
    return v;
  }
  const RawRecord* Find(const std::string& group, const std::string& name) const {
    for (const auto& r : records)
      if (r.group_id > 0 && groups.at(r.group_id) == group && r.name == name) return &r;
    return nullptr;
  }
  std::string String(const RawRecord& r, std::size_t index, std::size_t length) const {
    std::string s = bytes.substr(r.data_at + index * length, length);
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
  }
};

inline RawFile DecodeC3d(const std::string& bytes) {
  RawFile file{bytes, {}, {}, 0};
  EXPECT_EQ(file.Word(1), 0x5002);  // parameters at block 2, key 0x50
  file.parameter_start = 512 * (static_cast<std::uint8_t>(bytes[0]) - 1);
  const std::size_t p = file.parameter_start;
  EXPECT_EQ(static_cast<std::uint8_t>(bytes[p + 1]), 0x50);
  EXPECT_EQ(static_cast<std::uint8_t>(bytes[p + 3]), 84);  // Intel
  std::size_t at = p + 4;
  for (;;) {
    RawRecord r;
    r.at = at;
    const int length = std::abs(static_cast<std::int8_t>(bytes[at]));
    r.group_id = static_cast<std::int8_t>(bytes[at + 1]);
    r.name = bytes.substr(at + 2, length);
    r.offset_at = at + 2 + length;
    const std::int16_t next = file.I16(r.offset_at);
    if (r.group_id < 0) {
      file.groups[-r.group_id] = r.name;
    } else {
      r.type = static_cast<std::int8_t>(bytes[r.offset_at + 2]);
      const int dims = static_cast<std::uint8_t>(bytes[r.offset_at + 3]);
      r.elements = 1;
      for (int d = 0; d < dims; ++d) r.elements *= static_cast<std::uint8_t>(bytes[r.offset_at + 4 + d]);
      r.data_at = r.offset_at + 4 + dims;
      // The description follows the data; the next record follows the description exactly.
      const std::size_t description_at = r.data_at + r.elements * std::abs(r.type);
      if (next != 0) {
        EXPECT_EQ(r.offset_at + next, description_at + 1 + static_cast<std::uint8_t>(bytes[description_at]));
      }
    }
    file.records.push_back(r);
    if (next == 0) break;
    at = r.offset_at + next;
  }
  EXPECT_LE(at, p + 512 * static_cast<std::uint8_t>(bytes[p + 2]));
  return file;
}

}  // namespace facecap::test
