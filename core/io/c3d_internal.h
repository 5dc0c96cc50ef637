#pragma once
// Internals shared by the C3D reader and writer: byte order per processor type, and typed access to
// parameters held as core::Parameter (whose data is always normalised to Intel little-endian with
// IEEE floats, whatever the file's processor was).
#include <bit>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/parameter_group.h"

namespace facecap::core {
class Take;
}

namespace facecap::io::c3d {

static_assert(std::endian::native == std::endian::little, "facecap's C3D code assumes a little-endian host");

// C3D keeps counts (POINT:USED, ANALOG:USED, header words) in 16 bits: no file can index more.
inline constexpr std::uint64_t kMaxCount = 65535;
// A frame with no points and no analog values occupies no bytes, so nothing in the file can confirm
// how many there are; reader and writer believe at most what the header's 16-bit words can say.
inline constexpr std::uint64_t kMaxFramesWithoutData = 65535;

// The parameter section's 4th byte.
enum class Processor : std::uint8_t { kIntel = 84, kDec = 85, kMips = 86 };

const char* ProcessorName(Processor processor);

inline std::uint16_t LoadU16(const std::uint8_t* p, Processor processor) {
  if (processor == Processor::kMips) return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::int16_t LoadI16(const std::uint8_t* p, Processor processor) {
  return static_cast<std::int16_t>(LoadU16(p, processor));
}
inline float LoadIntelFloat(const std::uint8_t* p) {
  float value;
  std::memcpy(&value, p, 4);
  return value;
}
// DEC (VAX F-float): the 16-bit halves are swapped relative to little-endian IEEE and the exponent
// bias is 2 larger, so swapping the halves and dividing by 4 gives the IEEE value.
inline float LoadDecFloat(const std::uint8_t* p) {
  const std::uint8_t swapped[4] = {p[2], p[3], p[0], p[1]};
  return LoadIntelFloat(swapped) * 0.25f;
}
inline float LoadMipsFloat(const std::uint8_t* p) {
  const std::uint8_t swapped[4] = {p[3], p[2], p[1], p[0]};
  return LoadIntelFloat(swapped);
}
inline float LoadFloat(const std::uint8_t* p, Processor processor) {
  switch (processor) {
    case Processor::kIntel: return LoadIntelFloat(p);
    case Processor::kDec: return LoadDecFloat(p);
    case Processor::kMips: return LoadMipsFloat(p);
  }
  return 0.0f;
}

// Little-endian (Intel) stores into a buffer that is already sized.
inline void StoreU16(std::uint8_t* p, std::uint16_t value) {
  p[0] = static_cast<std::uint8_t>(value & 0xff);
  p[1] = static_cast<std::uint8_t>(value >> 8);
}
inline void StoreFloat(std::uint8_t* p, float value) { std::memcpy(p, &value, 4); }

// Upper-case ASCII copy (C3D names are upper case; readers compare case-insensitively).
std::string Upper(std::string_view text);
// Strips trailing spaces and NULs (C3D pads strings with spaces).
std::string TrimRight(std::string_view text);

// Parameter access on normalised data ---------------------------------------------------------
const core::Parameter* FindParameter(const std::vector<core::ParameterGroup>& groups, std::string_view group,
                                     std::string_view name);
// Every element as a number (char parameters give an empty vector). int16 elements are signed.
std::vector<double> Numbers(const core::Parameter& parameter);
// The first element as a number, when there is one.
std::optional<double> FirstNumber(const core::Parameter* parameter);
// The first element of an int16 parameter read as unsigned (counts such as POINT:USED and
// POINT:FRAMES are unsigned 16-bit in practice).
std::optional<std::uint32_t> FirstUnsigned(const core::Parameter* parameter);
// A char parameter as strings: dims [length, count…]; trailing padding removed.
std::vector<std::string> Strings(const core::Parameter& parameter);
// NAME, NAME2, NAME3 … concatenated (the convention for lists longer than 255 entries).
std::vector<std::string> StringsContinued(const std::vector<core::ParameterGroup>& groups, std::string_view group,
                                          std::string_view name);
std::vector<double> NumbersContinued(const std::vector<core::ParameterGroup>& groups, std::string_view group,
                                     std::string_view name);
// True when `name` is `base` or `base` followed by a continuation number (LABELS2, LABELS3…).
bool IsContinuation(std::string_view name, std::string_view base);

// Groups whose parameters facecap reads into Take fields (POINT, ANALOG, TRIAL, EVENT,
// MANUFACTURER); the rest of those groups and every other group travel in Take::extra_groups.
bool IsInterpretedGroup(std::string_view group);
// True when facecap reads `parameter` of `group` into a Take field (and the writer regenerates it),
// so it must not also be carried in extra_groups.
bool IsInterpreted(std::string_view group, const core::Parameter& parameter);
// What the reader keeps of the parameters it does not interpret: whole groups it does not know
// and the other parameters of those it does into take.extra_groups (written back), MANUFACTURER's
// text parameters as metadata "manufacturer.<name>".
void KeepUninterpretedGroups(const std::vector<core::ParameterGroup>& groups, core::Take& take);

// Parameter construction (for the writer) -----------------------------------------------------
core::Parameter MakeInt16(std::string name, const std::vector<int>& values, bool scalar = false);
core::Parameter MakeFloat(std::string name, const std::vector<float>& values, bool scalar = false);
core::Parameter MakeString(std::string name, std::string_view value);
core::Parameter MakeStrings(std::string name, const std::vector<std::string>& values);

}  // namespace facecap::io::c3d
