#include "prep/head_frame_session_gains.h"

#include <cmath>
#include <vector>

namespace facecap::prep {
namespace {

constexpr int kGainValues = 3 * detail::kSlideFeatures;  // a gain matrix, row-major

// A JSON array of exactly `size` finite numbers, or false.
bool ReadNumbers(const nlohmann::json& json, std::size_t size, std::vector<double>& out) {
  if (!json.is_array() || json.size() != size) return false;
  out.clear();
  for (const auto& value : json) {
    if (!value.is_number()) return false;
    out.push_back(value.get<double>());
    if (!std::isfinite(out.back())) return false;
  }
  return true;
}

}  // namespace

nlohmann::json SlideGainRecord(const HeadFrameSummary& summary) {
  nlohmann::json record = nlohmann::json::object();
  if (summary.slide_model_session_gains) return record;  // held, not fitted: the take said nothing of its own
  for (std::size_t i = 0; i < summary.slide_model_gains.size() && i < summary.slide_model_information.size(); ++i) {
    if (summary.slide_model_drivers[i].empty()) continue;  // a rigid reference (an ear): no gain to pool
    const Eigen::MatrixXd& information = summary.slide_model_information[i];
    if (information.rows() != kGainValues || information.cols() != kGainValues) continue;
    nlohmann::json gain = nlohmann::json::array(), info = nlohmann::json::array();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < detail::kSlideFeatures; ++c) gain.push_back(summary.slide_model_gains[i](r, c));
    for (int r = 0; r < kGainValues; ++r)
      for (int c = 0; c < kGainValues; ++c) info.push_back(information(r, c));
    record[summary.reference_names[i]] = {{"gain", std::move(gain)}, {"information", std::move(info)}};
  }
  return record;
}

bool AddSlideGainRecord(HeadFrameModelBuilder& builder, const nlohmann::json& record, std::string* what) {
  const auto fail = [&](const std::string& why) {
    if (what) *what = why;
    return false;
  };
  if (!record.is_object()) return fail("the slide-model record is not an object");
  std::vector<std::string> names;
  std::vector<detail::SlideGain> gains;
  std::vector<Eigen::MatrixXd> informations;
  std::vector<double> values;
  for (const auto& [name, fit] : record.items()) {
    if (!fit.is_object() || !fit.contains("gain") || !fit.contains("information"))
      return fail("reference '" + name + "': expected {\"gain\": [...], \"information\": [...]}");
    if (!ReadNumbers(fit["gain"], kGainValues, values))
      return fail("reference '" + name + "': \"gain\" must hold " + std::to_string(kGainValues) + " finite numbers");
    detail::SlideGain gain;
    for (int k = 0; k < kGainValues; ++k) gain(k / detail::kSlideFeatures, k % detail::kSlideFeatures) = values[k];
    if (!ReadNumbers(fit["information"], kGainValues * kGainValues, values))
      return fail("reference '" + name + "': \"information\" must hold " + std::to_string(kGainValues * kGainValues) +
                  " finite numbers");
    Eigen::MatrixXd information(kGainValues, kGainValues);
    for (int k = 0; k < kGainValues * kGainValues; ++k) information(k / kGainValues, k % kGainValues) = values[k];
    // An information matrix is symmetric with a non-negative diagonal; anything else would tilt
    // every take's pooled gains, so the record is refused whole.
    if (!information.isApprox(information.transpose(), 1e-9) || (information.diagonal().array() < 0).any())
      return fail("reference '" + name + "': \"information\" is not symmetric with a non-negative diagonal");
    names.push_back(name);
    gains.push_back(gain);
    informations.push_back(std::move(information));
  }
  builder.AddSlideGains(names, gains, informations);
  return true;
}

bool IsHeadFrameFitEntry(const core::HistoryEntry& entry) {
  return entry.stage == core::Stage::kHeadFrame && !entry.details.contains("step");
}

nlohmann::json LastSlideGainRecord(const core::TakeInfo& info) {
  for (auto entry = info.history.rbegin(); entry != info.history.rend(); ++entry) {
    if (!IsHeadFrameFitEntry(*entry)) continue;
    const auto found = entry->details.find(kSlideModelTakeFitKey);
    if (found == entry->details.end() || !found->is_object() || found->empty()) return nullptr;
    return *found;
  }
  return nullptr;
}

}  // namespace facecap::prep
