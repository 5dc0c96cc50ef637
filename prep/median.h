#pragma once
// The upper median of a sample: the element at position n / 2 once ordered, no interpolation
// (what prep's robust scales and positions need); `if_empty` when there is none.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace facecap::prep {

inline double UpperMedian(std::vector<double> values, double if_empty) {
  if (values.empty()) return if_empty;
  const auto middle = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), middle, values.end());
  return *middle;
}

}  // namespace facecap::prep
