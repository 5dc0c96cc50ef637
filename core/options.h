#pragma once
// Helpers for the Options::Check() convention: every rule violation names the field, its value and
// the rule, e.g. "max_gap_s = -1 must be >= 0".
#include <sstream>
#include <string>
#include <string_view>

#include "core/error.h"

namespace facecap {

template <typename T>
std::string DescribeValue(const T& value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// Throws OptionsError("<owner>.<field> = <value> <rule>") unless `ok`.
template <typename T>
void CheckOption(bool ok, std::string_view owner, std::string_view field, const T& value,
                 std::string_view rule) {
  if (ok) return;
  std::string message;
  if (!owner.empty()) message.append(owner).append(".");
  message.append(field).append(" = ").append(DescribeValue(value)).append(" ").append(rule);
  throw OptionsError(message);
}

}  // namespace facecap
