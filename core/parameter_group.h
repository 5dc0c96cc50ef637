#pragma once
// A format-neutral copy of a C3D parameter group, used to carry groups facecap does not interpret
// through a read/write round trip unchanged.
#include <cstdint>
#include <string>
#include <vector>

namespace facecap::core {

struct Parameter {
  std::string name;
  std::string description;
  // C3D element type: −1 char, 1 byte, 2 int16, 4 float.
  std::int8_t type = 1;
  std::vector<std::uint8_t> dimensions;
  // Element data normalised to little-endian Intel storage (IEEE floats), dimensions' product × |type|.
  std::vector<std::uint8_t> data;
  bool locked = false;
};

struct ParameterGroup {
  std::string name;
  std::string description;
  bool locked = false;
  std::vector<Parameter> parameters;
};

}  // namespace facecap::core
