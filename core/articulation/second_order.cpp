#include "core/articulation/second_order.h"

#include <string>

#include "core/error.h"
#include "core/options.h"

namespace facecap::core {

std::vector<double> CriticallyDampedResponse(std::span<const double> targets, double rate_hz,
                                             double time_constant_s, double x0) {
  constexpr const char* kOwner = "CriticallyDampedResponse";
  CheckOption(std::isfinite(rate_hz) && rate_hz > 0.0, kOwner, "rate_hz", rate_hz, "must be finite and > 0");
  CheckOption(std::isfinite(time_constant_s) && time_constant_s > 0.0, kOwner, "time_constant_s", time_constant_s,
              "must be finite and > 0 (s)");
  CheckOption(std::isfinite(x0), kOwner, "x0", x0, "must be finite");
  for (std::size_t k = 0; k < targets.size(); ++k)
    if (!std::isfinite(targets[k]))
      throw Error("CriticallyDampedResponse: targets[" + std::to_string(k) + "] is not finite");
  std::vector<double> out(targets.size());
  CriticallyDampedResponseT<double>(targets.data(), targets.size(), rate_hz, time_constant_s, x0, out.data());
  return out;
}

}  // namespace facecap::core
