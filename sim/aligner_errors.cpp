#include "sim/aligner_errors.h"

#include <algorithm>
#include <cmath>

#include "core/options.h"

namespace facecap::sim {

void AlignerErrorOptions::Check() const {
  auto in = [](double value, double lo, double hi) { return std::isfinite(value) && value >= lo && value <= hi; };
  for (const auto& [field, rate] : {std::pair{"misplaced_boundary_rate", misplaced_boundary_rate},
                                    std::pair{"merge_rate", merge_rate}, std::pair{"split_rate", split_rate}})
    CheckOption(in(rate, 0, 1), "aligner errors", field, rate, "must be in [0, 1]");
  CheckOption(in(misplaced_min_s, 1e-3, 0.2), "aligner errors", "misplaced_min_s", misplaced_min_s,
              "must be in [0.001, 0.2]");
  CheckOption(in(misplaced_max_s, misplaced_min_s, 0.2), "aligner errors", "misplaced_max_s", misplaced_max_s,
              "must be in [misplaced_min_s, 0.2]");
  CheckOption(in(short_phone_s, 1e-3, 0.2), "aligner errors", "short_phone_s", short_phone_s, "must be in [0.001, 0.2]");
  CheckOption(in(long_phone_s, 0.05, 1), "aligner errors", "long_phone_s", long_phone_s, "must be in [0.05, 1]");
}

AlignerErrorCounts ApplyAlignerErrors(std::vector<core::Interval>& phones, const AlignerErrorOptions& options,
                                      std::mt19937_64& rng) {
  options.Check();
  AlignerErrorCounts counts;
  if (!options.any() || phones.size() < 3) return counts;
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto duration = [](const core::Interval& p) { return p.end_s - p.start_s; };

  // Short phones vanish into their longer neighbour (the edge silences stay).
  for (std::size_t k = 1; k + 1 < phones.size();) {
    if (duration(phones[k]) >= options.short_phone_s) {
      ++k;
      continue;
    }
    ++counts.short_phones;
    if (unit(rng) >= options.merge_rate) {
      ++k;
      continue;
    }
    const bool left_inner = k - 1 > 0, right_inner = k + 1 < phones.size() - 1;
    if (!left_inner && !right_inner) {  // the utterance's only phone: an aligner always places it
      ++k;
      continue;
    }
    ++counts.merged;
    const bool to_left = left_inner && (!right_inner || duration(phones[k - 1]) >= duration(phones[k + 1]));
    if (to_left) phones[k - 1].end_s = phones[k].end_s;
    else phones[k + 1].start_s = phones[k].start_s;
    phones.erase(phones.begin() + static_cast<std::ptrdiff_t>(k));
  }
  // Long phones are cut in two somewhere in their middle third.
  for (std::size_t k = 1; k + 1 < phones.size(); ++k) {
    if (duration(phones[k]) <= options.long_phone_s) continue;
    ++counts.long_phones;
    if (unit(rng) >= options.split_rate) continue;
    ++counts.split;
    const double cut = phones[k].start_s + duration(phones[k]) * (1.0 + unit(rng)) / 3.0;
    core::Interval second = phones[k];
    second.start_s = cut;
    phones[k].end_s = cut;
    phones.insert(phones.begin() + static_cast<std::ptrdiff_t>(k) + 1, second);
    ++k;  // the second half is not split again
  }
  // Some inner boundaries land 30–80 ms off, either way, within their neighbours' other ends.
  constexpr double kSpare_s = 0.010;
  for (std::size_t k = 1; k < phones.size(); ++k) {
    ++counts.boundaries;
    if (unit(rng) >= options.misplaced_boundary_rate) continue;
    const double shift = (options.misplaced_min_s + unit(rng) * (options.misplaced_max_s - options.misplaced_min_s)) *
                         (unit(rng) < 0.5 ? -1.0 : 1.0);
    const double lo = phones[k - 1].start_s + kSpare_s, hi = phones[k].end_s - kSpare_s;
    if (lo >= hi) continue;
    const double moved = std::clamp(phones[k].start_s + shift, lo, hi);
    if (std::abs(moved - phones[k].start_s) < options.misplaced_min_s) continue;  // no room to move that far
    ++counts.misplaced;
    phones[k - 1].end_s = moved;
    phones[k].start_s = moved;
  }
  return counts;
}

}  // namespace facecap::sim
