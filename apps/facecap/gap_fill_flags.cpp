#include "apps/facecap/gap_fill_flags.h"

#include <utility>

#include "core/error.h"

namespace facecap::cli {

void AddGapFillFlags(CLI::App* command, GapFillFlags& flags) {
  prep::GapFillOptions& o = flags.options;
  const std::string group = "Gap filling";
  command->add_option("--max-gap", o.max_gap_s, "Longest gap filled, in seconds; longer ones stay missing")
      ->capture_default_str()
      ->group(group);
  command->add_option("--pchip-max-gap", o.pchip_max_gap_s,
                      "Gaps up to this long (s) are filled by PCHIP without a validation contest")
      ->capture_default_str()
      ->group(group);
  command->add_option("--method", flags.method,
                      "auto (per gap, the method with the lowest error on validation gaps cut from the take), "
                      "pchip, pca, rigid or pattern")
      ->capture_default_str()
      ->group(group);
  command->add_option("--markers", o.markers, "Fill only these markers' gaps, e.g. UpperLipMid,Chin (default all)")
      ->delimiter(',')
      ->group(group);
  command->add_option("--donors", o.donors,
                      "Donor markers of the rigid and pattern fills, e.g. Nose,LeftEar,RightEar (default: the best "
                      "by how steadily they move with the marker; rigid needs at least 3)")
      ->delimiter(',')
      ->group(group);
  command->add_option("--pca-variance", o.pca_variance,
                      "Variance share the PCA keeps when it cannot be validated (also one of the shares tried)")
      ->capture_default_str()
      ->group(group);
  command->add_option("--pca-components", o.pca_components, "A fixed number of PCA components (0 = validated shares)")
      ->capture_default_str()
      ->group(group);
  command->add_option("--validation-gaps", o.validation_gaps, "Artificial gaps each gap's choice is judged on")
      ->capture_default_str()
      ->group(group);
  command->add_option("--window", o.window_s, "Methods learn from the gap ± this many seconds (or 10 gap lengths)")
      ->capture_default_str()
      ->group(group);
}

std::string NameGapFillFlag(const std::string& message) {
  // Longest field names first, so pchip_max_gap_s is not taken for max_gap_s.
  static const std::pair<const char*, const char*> fields[] = {
      {"gap_fill.pchip_max_gap_s", "--pchip-max-gap"}, {"gap_fill.max_gap_s", "--max-gap"},
      {"gap_fill.method", "--method"},                 {"gap_fill.markers", "--markers"},
      {"gap_fill.donors", "--donors"},
      {"gap_fill.pca_variance", "--pca-variance"},     {"gap_fill.pca_components", "--pca-components"},
      {"gap_fill.validation_gaps", "--validation-gaps"}, {"gap_fill.window_s", "--window"},
  };
  for (const auto& [field, flag] : fields)
    if (message.find(field) != std::string::npos) return std::string(flag) + ": " + message;
  return message;
}

prep::GapFillOptions GapFillOptionsFrom(const GapFillFlags& flags) {
  prep::GapFillOptions options = flags.options;
  try {
    options.method = prep::ParseGapFillMethod(flags.method);
    options.Check();
  } catch (const OptionsError& error) {
    throw OptionsError(NameGapFillFlag(error.what()));
  }
  return options;
}

}  // namespace facecap::cli
