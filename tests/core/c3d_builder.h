#pragma once
// Builds small Intel C3D files by hand, parameter by parameter, so tests can make files that our
// own writer never would: counts stored as floats, frame counts with no data behind them, records
// whose offsets lie. Header-only so both the core tests and the CLI tests can use it.
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <vector>

namespace facecap::test {

// A built file's bytes as the C3D parser takes them.
inline std::span<const std::uint8_t> Bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

struct C3dParameter {
  std::string group, name;
  std::int8_t type = 2;  // -1 char, 1 byte, 2 int16, 4 float
  std::vector<std::uint8_t> dimensions;
  std::vector<std::uint8_t> data;
};

inline C3dParameter C3dInt16(std::string group, std::string name, std::int16_t value) {
  C3dParameter p{std::move(group), std::move(name), 2, {}, {}};
  p.data = {static_cast<std::uint8_t>(value & 0xff), static_cast<std::uint8_t>((value >> 8) & 0xff)};
  return p;
}
inline C3dParameter C3dFloat(std::string group, std::string name, float value) {
  C3dParameter p{std::move(group), std::move(name), 4, {}, std::vector<std::uint8_t>(4)};
  std::memcpy(p.data.data(), &value, 4);
  return p;
}
// TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD style: a 32-bit number as two int16 words, low first.
inline C3dParameter C3dField32(std::string group, std::string name, std::uint32_t value) {
  C3dParameter p{std::move(group), std::move(name), 2, {2}, {}};
  p.data = {static_cast<std::uint8_t>(value & 0xff), static_cast<std::uint8_t>((value >> 8) & 0xff),
            static_cast<std::uint8_t>((value >> 16) & 0xff), static_cast<std::uint8_t>(value >> 24)};
  return p;
}

struct C3dFile {
  std::uint16_t points = 0;            // header word 2
  std::uint16_t analog_per_frame = 0;  // header word 3 (all channels)
  std::uint16_t first_frame = 1, last_frame = 0;
  float scale = -1.0f;  // header word 7 (negative: float storage)
  float rate_hz = 100.0f;
  std::vector<C3dParameter> parameters;
  std::string data;  // appended at the data start block

  std::string Build() const {
    std::string params(4, '\0');
    params[1] = 0x50;
    params[3] = 84;  // Intel
    std::vector<std::string> groups;
    auto group_id = [&](const std::string& name) {
      for (std::size_t i = 0; i < groups.size(); ++i)
        if (groups[i] == name) return static_cast<int>(i + 1);
      groups.push_back(name);
      return static_cast<int>(groups.size());
    };
    for (const auto& p : parameters) group_id(p.group);
    auto put16 = [](std::string& s, std::int16_t v) {
      s.push_back(static_cast<char>(v & 0xff));
      s.push_back(static_cast<char>((v >> 8) & 0xff));
    };
    for (std::size_t g = 0; g < groups.size(); ++g) {
      params.push_back(static_cast<char>(groups[g].size()));
      params.push_back(static_cast<char>(-static_cast<int>(g + 1)));
      params += groups[g];
      put16(params, 3);  // offset field (2) + description length (1)
      params.push_back('\0');
    }
    for (const auto& p : parameters) {
      params.push_back(static_cast<char>(p.name.size()));
      params.push_back(static_cast<char>(group_id(p.group)));
      params += p.name;
      put16(params, static_cast<std::int16_t>(2 + 2 + p.dimensions.size() + p.data.size() + 1));
      params.push_back(static_cast<char>(p.type));
      params.push_back(static_cast<char>(p.dimensions.size()));
      params.append(p.dimensions.begin(), p.dimensions.end());
      params.append(p.data.begin(), p.data.end());
      params.push_back('\0');
    }
    params += std::string(2, '\0');  // end of the chain
    const std::size_t blocks = (params.size() + 511) / 512;
    params.resize(512 * blocks, '\0');
    params[2] = static_cast<char>(blocks);
    std::string header(512, '\0');
    auto word = [&](int k, std::uint16_t v) {
      header[2 * (k - 1)] = static_cast<char>(v & 0xff);
      header[2 * (k - 1) + 1] = static_cast<char>(v >> 8);
    };
    header[0] = 2;
    header[1] = 0x50;
    word(2, points);
    word(3, analog_per_frame);
    word(4, first_frame);
    word(5, last_frame);
    std::memcpy(&header[12], &scale, 4);
    word(9, static_cast<std::uint16_t>(2 + blocks));
    std::memcpy(&header[20], &rate_hz, 4);
    return header + params + data;
  }
};

}  // namespace facecap::test
