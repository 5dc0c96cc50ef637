// The gap filler's choice: every candidate fills artificial gaps of the real gap's length, cut
// where the marker is known and carrying the real gap's pattern of other missing markers; the one
// with the lowest error fills the real gap.
#include "prep/gap_fill_validate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace facecap::prep::gap_internal {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Candidate {
  enum class Kind { kPchip, kPca, kRigid, kPattern } kind = Kind::kPchip;
  double variance = 0.0;    // kPca without a fixed component count
  std::vector<int> donors;  // kRigid (3 or 4), kPattern (1)
  double sum2 = 0.0;        // squared 3-D error over the validation gaps' samples
  Index samples = 0;
  bool failed = false;      // could not fill one of the validation gaps
  double Rmse() const { return samples > 0 ? std::sqrt(sum2 / static_cast<double>(samples)) : kNaN; }
};

bool Allowed(GapFillOptions::Method method, Candidate::Kind kind) {
  using Method = GapFillOptions::Method;
  switch (method) {
    case Method::kAuto: return true;
    case Method::kPchip: return kind == Candidate::Kind::kPchip;
    case Method::kPca: return kind == Candidate::Kind::kPca;
    case Method::kRigid: return kind == Candidate::Kind::kRigid;
    case Method::kPattern: return kind == Candidate::Kind::kPattern;
  }
  return false;
}

const char* KindName(Candidate::Kind kind) {
  switch (kind) {
    case Candidate::Kind::kPchip: return "pchip";
    case Candidate::Kind::kPca: return "pca";
    case Candidate::Kind::kRigid: return "rigid";
    case Candidate::Kind::kPattern: return "pattern";
  }
  return "?";
}

std::string DonorNames(const std::vector<int>& donors, const std::vector<std::string>& names) {
  std::string text;
  for (int j : donors) text += (text.empty() ? "" : " ") + names[static_cast<std::size_t>(j)];
  return text;
}

}  // namespace

std::vector<Gap> ValidationGaps(const Data& d, const Gap& gap, Index length, const Window& window, int wanted) {
  const int m = gap.marker;
  const Index margin = kResidualAnchors;
  // usable_before[i]: usable frames of m in [window.first, window.first + i).
  std::vector<Index> usable_before(static_cast<std::size_t>(window.end - window.first + 1), 0);
  for (Index f = window.first; f < window.end; ++f)
    usable_before[static_cast<std::size_t>(f - window.first + 1)] =
        usable_before[static_cast<std::size_t>(f - window.first)] + (d.Usable(f, m) ? 1 : 0);
  const auto all_usable = [&](Index first, Index end) {
    return usable_before[static_cast<std::size_t>(end - window.first)] -
               usable_before[static_cast<std::size_t>(first - window.first)] ==
           end - first;
  };
  // The marker must be known over the validation gap and its anchors; that alone keeps a
  // validation gap off the real one, whose frames the marker lacks.
  std::vector<Index> starts;
  for (Index s = window.first + margin; s + length + margin <= window.end; ++s)
    if (all_usable(s - margin, s + length + margin)) starts.push_back(s);
  std::vector<Gap> gaps;
  if (starts.empty() || wanted <= 0) return gaps;
  // Spread evenly over the candidates, skipping any that would overlap one already taken.
  for (int i = 0; i < wanted; ++i) {
    const auto index = static_cast<std::size_t>((static_cast<double>(i) + 0.5) * static_cast<double>(starts.size()) /
                                                wanted);
    const Index s = starts[std::min(index, starts.size() - 1)];
    const bool overlaps = std::any_of(gaps.begin(), gaps.end(), [&](const Gap& g) {
      return s < g.end() + 2 * margin && g.first < s + length + 2 * margin;
    });
    if (!overlaps) gaps.push_back({m, s, length});
  }
  return gaps;
}

Choice ChooseAndFill(const Data& d, const Gap& gap, double rate_hz, const GapFillOptions& options,
                     const std::vector<std::string>& names) {
  using Method = GapFillOptions::Method;
  using Kind = Candidate::Kind;
  Choice choice;
  const Window window = WindowAround(d, gap, rate_hz, options.window_s);
  const View real{&d, {-1, 0, 0}, nullptr};

  // Candidates, PCHIP first so that a tie keeps it.
  std::vector<Candidate> candidates;
  candidates.push_back({});
  LocalPca pca;
  const bool pca_ready = Allowed(options.method, Kind::kPca) && pca.Prepare(d, gap, window, options.min_training_frames);
  if (pca_ready) {
    std::vector<double> shares = {0.95, 0.99, 0.995, 0.999, 0.9999, options.pca_variance};
    if (options.pca_components > 0) shares = {options.pca_variance};  // one candidate: the fixed count
    std::sort(shares.begin(), shares.end());
    shares.erase(std::unique(shares.begin(), shares.end()), shares.end());
    // The share asked for first: without validation gaps, it is the one used.
    std::stable_partition(shares.begin(), shares.end(), [&](double s) { return s == options.pca_variance; });
    for (double share : shares) candidates.push_back({Kind::kPca, share, {}});
  }
  // The user's donors (options.donors) replace the ranking: all of them carry the rigid fill, each
  // is a pattern candidate.
  std::vector<int> chosen;
  for (const std::string& donor : options.donors) {
    const auto it = std::find(names.begin(), names.end(), donor);
    const int j = static_cast<int>(it - names.begin());
    if (it != names.end() && j != gap.marker && std::find(chosen.begin(), chosen.end(), j) == chosen.end())
      chosen.push_back(j);
  }
  if (!options.donors.empty()) {
    if (Allowed(options.method, Kind::kRigid) && chosen.size() >= 3) candidates.push_back({Kind::kRigid, 0.0, chosen});
    if (Allowed(options.method, Kind::kPattern))
      for (int j : chosen) candidates.push_back({Kind::kPattern, 0.0, {j}});
  } else if (Allowed(options.method, Kind::kRigid) || Allowed(options.method, Kind::kPattern)) {
    const DonorRanking ranking = RankDonors(d, gap, window);
    if (Allowed(options.method, Kind::kRigid))
      for (std::size_t n : {std::size_t{3}, std::size_t{4}})
        if (ranking.rigid.size() >= n)
          candidates.push_back({Kind::kRigid, 0.0, {ranking.rigid.begin(), ranking.rigid.begin() + static_cast<long>(n)}});
    if (Allowed(options.method, Kind::kPattern))
      for (std::size_t i = 0; i < std::min<std::size_t>(2, ranking.pattern.size()); ++i)
        candidates.push_back({Kind::kPattern, 0.0, {ranking.pattern[i]}});
  }
  const auto components = [&](const Candidate& c) {
    return options.pca_components > 0 ? std::min(options.pca_components, pca.ComponentsFor(1.0))
                                      : pca.ComponentsFor(c.variance);
  };
  const auto fill_with = [&](Candidate& c, const View& v, const Gap& g, Fill& out) {
    switch (c.kind) {
      case Kind::kPchip: return FillPchip(v, g, out);
      case Kind::kPca: return pca.FillGap(v, g, components(c), out);
      case Kind::kRigid: return FillRigid(v, g, c.donors, out);
      case Kind::kPattern: return FillPattern(v, g, c.donors.front(), out);
    }
    return false;
  };

  // Validation: the real gap's missing pattern laid over each artificial gap.
  const Index pchip_max = static_cast<Index>(std::floor(options.pchip_max_gap_s * rate_hz + 1e-6));
  const bool contest = !(options.method == Method::kAuto && gap.count <= pchip_max);
  // Validation gaps as long as the real one; where the take has no room for two of them, shorter
  // ones (down to a quarter of the gap), which still rank the candidates better than no contest.
  std::vector<Gap> validation;
  Index validation_length = gap.count;
  if (contest)
    for (const Index length : {gap.count, (3 * gap.count) / 4, gap.count / 2, gap.count / 4}) {
      if (length < 2) break;
      std::vector<Gap> found = ValidationGaps(d, gap, length, window, options.validation_gaps);
      if (found.size() > validation.size()) {
        validation = std::move(found);
        validation_length = length;
      }
      if (validation.size() >= std::min<std::size_t>(2, static_cast<std::size_t>(options.validation_gaps))) break;
    }
  // The real gap's pattern of other missing markers, its middle part when the validation gaps are
  // shorter.
  const Index offset = (gap.count - validation_length) / 2;
  std::vector<std::uint8_t> pattern(static_cast<std::size_t>(validation_length * d.markers));
  for (Index i = 0; i < validation_length; ++i)
    for (int j = 0; j < d.markers; ++j)
      pattern[static_cast<std::size_t>(i * d.markers + j)] = d.Usable(gap.first + offset + i, j) ? 0 : 1;
  // Rigid and pattern fills drift with the gap's length (their offsets are anchored only at its
  // edges), so shorter validation gaps would favour them unfairly: they compete only on gaps of the
  // real length. The PCA's error hardly depends on length, PCHIP's grows with it (so shorter gaps
  // favour PCHIP, which keeps the choice cautious).
  if (validation_length < gap.count)
    for (Candidate& c : candidates)
      if (c.kind == Kind::kRigid || c.kind == Kind::kPattern) c.failed = true;
  for (const Gap& vg : validation) {
    const View view{&d, vg, &pattern};
    const bool pca_fitted = pca_ready && pca.Fit(d, &vg);
    std::map<int, std::pair<bool, double>> pca_by_k;  // components → (filled, squared error)
    for (Candidate& c : candidates) {
      if (c.failed) continue;
      if (c.kind == Kind::kPca && !pca_fitted) {
        c.failed = true;
        continue;
      }
      const int k = c.kind == Kind::kPca ? components(c) : 0;
      if (c.kind == Kind::kPca && pca_by_k.count(k)) {
        c.failed = !pca_by_k[k].first;
        c.sum2 += pca_by_k[k].second;
        c.samples += vg.count;
        continue;
      }
      Fill values;
      const bool ok = fill_with(c, view, vg, values);
      double sum2 = 0;
      if (ok)
        for (Index i = 0; i < vg.count; ++i) sum2 += (values.row(i).transpose() - d.At(vg.first + i, vg.marker)).squaredNorm();
      if (c.kind == Kind::kPca) pca_by_k[k] = {ok, sum2};
      c.failed = !ok;
      c.sum2 += sum2;
      c.samples += vg.count;
    }
  }
  choice.validation_gaps = static_cast<int>(validation.size());
  choice.validation_frames = validation.empty() ? 0 : validation_length;
  if (!validation.empty() && !candidates.front().failed) choice.pchip_rmse = candidates.front().Rmse();

  // The order to try on the real gap: by validation error (PCHIP wins ties), or, without
  // validation, in the order built (the PCA at pca_variance before PCHIP in kAuto).
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < candidates.size(); ++i)
    if (Allowed(options.method, candidates[i].kind) && !candidates[i].failed &&
        (contest || candidates[i].kind == Kind::kPchip))
      order.push_back(i);
  if (!validation.empty())
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return candidates[a].Rmse() < candidates[b].Rmse(); });
  else if (options.method == Method::kAuto)
    std::stable_partition(order.begin(), order.end(), [&](std::size_t i) { return candidates[i].kind != Kind::kPchip; });

  bool pca_full_fit = false;
  for (std::size_t i : order) {
    Candidate& c = candidates[i];
    if (c.kind == Kind::kPca && !pca_full_fit) {
      if (!pca.Fit(d, nullptr)) continue;
      pca_full_fit = true;
    }
    if (!fill_with(c, real, gap, choice.values)) continue;
    choice.filled = true;
    choice.method = KindName(c.kind);
    if (!validation.empty()) choice.validation_rmse = c.Rmse();
    if (c.kind == Kind::kPca) {
      choice.components = components(c);
      choice.detail = std::to_string(choice.components) + " components, " + std::to_string(pca.donors().size()) +
                      " donors, " + std::to_string(pca.training_frames()) + " training frames";
    } else if (c.kind == Kind::kRigid) {
      choice.detail = "donors " + DonorNames(c.donors, names);
    } else if (c.kind == Kind::kPattern) {
      choice.detail = "donor " + DonorNames(c.donors, names);
    }
    break;
  }
  if (options.method != Method::kAuto && options.method != Method::kPchip && choice.method != ToString(options.method)) {
    // The method asked for could not fill this gap: PCHIP instead, saying why.
    choice.fallback = true;
    choice.reason = std::string(ToString(options.method)) + " not possible here (" +
                    (options.method == Method::kPca     ? "too few donors or training frames"
                     : !options.donors.empty()             ? "the chosen donors are too few or missing at the gap's edges"
                     : options.method == Method::kRigid    ? "fewer than 3 donors at the gap's edges"
                                                           : "no donor at the gap's edges") +
                    "); pchip instead";
    Candidate& pchip = candidates.front();
    choice.filled = FillPchip(real, gap, choice.values);
    choice.method = choice.filled ? "pchip" : "";
    if (!validation.empty() && !pchip.failed) choice.validation_rmse = pchip.Rmse();
  }
  if (!choice.filled) {
    choice.method.clear();
    choice.reason = "no usable sample beside the gap";
  }
  return choice;
}

}  // namespace facecap::prep::gap_internal
