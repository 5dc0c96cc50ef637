#include "core/articulation/cohen_massaro.h"

#include <string>

#include "core/error.h"
#include "core/options.h"

namespace facecap::core {

std::string DominanceAlphaRange() {
  return "[" + DescribeValue(kMinDominanceAlpha) + ", " + DescribeValue(kMaxDominanceAlpha) + "]";
}
namespace {

constexpr const char* kOwner = "CohenMassaroParameters";

void CheckDominance(const std::vector<DominanceParameters>& dominance) {
  CheckOption(!dominance.empty(), kOwner, "dominance.size()", dominance.size(), "must be > 0 (one per viseme class)");
  for (std::size_t v = 0; v < dominance.size(); ++v) {
    const auto& d = dominance[v];
    const std::string field = "dominance[" + std::to_string(v) + "]";
    CheckOption(std::isfinite(d.magnitude) && d.magnitude > 0.0, kOwner, field + ".magnitude", d.magnitude,
                "must be finite and > 0");
    CheckOption(std::isfinite(d.theta) && d.theta > 0.0, kOwner, field + ".theta", d.theta,
                "must be finite and > 0 (s^-alpha)");
    CheckOption(std::isfinite(d.phi) && d.phi > 0.0, kOwner, field + ".phi", d.phi,
                "must be finite and > 0 (s^-alpha)");
    CheckOption(d.alpha >= kMinDominanceAlpha && d.alpha <= kMaxDominanceAlpha, kOwner, field + ".alpha", d.alpha,
                "must be in " + DominanceAlphaRange());
  }
}

void CheckTimes(std::span<const double> times) {
  for (std::size_t k = 0; k < times.size(); ++k)
    if (!std::isfinite(times[k]))
      throw Error("Cohen-Massaro: times[" + std::to_string(k) + "] is not finite");
}

}  // namespace

void CohenMassaroParameters::Check() const {
  CheckOption(!target.empty(), kOwner, "target.size()", target.size(), "must be > 0 (one per viseme class)");
  CheckOption(dominance.size() == target.size(), kOwner, "dominance.size()", dominance.size(),
              "must equal target.size() = " + std::to_string(target.size()));
  for (std::size_t v = 0; v < target.size(); ++v)
    CheckOption(std::isfinite(target[v]), kOwner, "target[" + std::to_string(v) + "]", target[v], "must be finite");
  CheckDominance(dominance);
}

void CheckSegments(std::span<const Segment> segments, int class_count) {
  if (segments.empty())
    throw Error("Cohen-Massaro needs at least one segment (give silence its own segment and viseme class)");
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const Segment& s = segments[i];
    const std::string where = "segment " + std::to_string(i);
    if (!std::isfinite(s.start_s) || !std::isfinite(s.end_s) || s.start_s > s.end_s)
      throw Error(where + " [" + std::to_string(s.start_s) + ", " + std::to_string(s.end_s) +
                  "] s must have finite times with start <= end");
    if (s.viseme < 0 || s.viseme >= class_count)
      throw Error(where + " has viseme class " + std::to_string(s.viseme) + ", outside [0, " +
                  std::to_string(class_count) + ") of the parameters");
  }
}

Eigen::VectorXd EvaluateCohenMassaro(const CohenMassaroParameters& parameters, std::span<const Segment> segments,
                                     std::span<const double> times) {
  parameters.Check();
  CheckSegments(segments, parameters.class_count());
  CheckTimes(times);
  Eigen::VectorXd z(static_cast<Eigen::Index>(times.size()));
  const std::span<const double> targets(parameters.target);
  const std::span<const DominanceParameters> dominance(parameters.dominance);
  for (std::size_t k = 0; k < times.size(); ++k)
    z[static_cast<Eigen::Index>(k)] = CohenMassaroValue<double>(segments, times[k], targets, dominance);
  return z;
}

Eigen::MatrixXd CohenMassaroWeights(const CohenMassaroParameters& parameters, std::span<const Segment> segments,
                                    std::span<const double> times) {
  CheckDominance(parameters.dominance);
  const int classes = static_cast<int>(parameters.dominance.size());
  CheckSegments(segments, classes);
  CheckTimes(times);
  const std::span<const DominanceParameters> dominance(parameters.dominance);
  Eigen::MatrixXd weights(static_cast<Eigen::Index>(times.size()), classes);
  // Column v is z with a unit target on class v and 0 elsewhere: exact, and reuses the one
  // evaluator (so weights and values can never disagree on the numerics).
  std::vector<double> indicator(static_cast<std::size_t>(classes), 0.0);
  for (int v = 0; v < classes; ++v) {
    indicator[static_cast<std::size_t>(v)] = 1.0;
    for (std::size_t k = 0; k < times.size(); ++k)
      weights(static_cast<Eigen::Index>(k), v) =
          CohenMassaroValue<double>(segments, times[k], std::span<const double>(indicator), dominance);
    indicator[static_cast<std::size_t>(v)] = 0.0;
  }
  return weights;
}

}  // namespace facecap::core
