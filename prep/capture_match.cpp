#include "prep/capture_match.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace facecap::prep {

FileMatch MatchCaptures(const std::vector<double>& take_start_s, const std::vector<MatchCandidate>& candidates,
                        const MatchRule& rule, const JobControl& job) {
  const int takes = static_cast<int>(take_start_s.size()), count = static_cast<int>(candidates.size());
  FileMatch match{std::vector<int>(take_start_s.size(), -1), std::vector<std::vector<int>>(take_start_s.size())};
  if (candidates.empty()) return match;
  const auto start = [&](int k) { return take_start_s[candidates[k].take]; };
  const auto allowed = [&](double dt) { return 1e-6 * rule.max_drift_ppm * std::abs(dt) + rule.tolerance_s; };

  // Per take its candidates by audio time; takes by start time.
  std::vector<std::vector<int>> by_take(take_start_s.size());
  int captures = 0;
  for (int k = 0; k < count; ++k) by_take[candidates[k].take].push_back(k), captures = std::max(captures, candidates[k].capture + 1);
  for (auto& list : by_take)
    std::sort(list.begin(), list.end(), [&](int a, int b) { return candidates[a].audio_s < candidates[b].audio_s; });
  std::vector<int> order(take_start_s.size()), position(take_start_s.size());
  for (int t = 0; t < takes; ++t) order[t] = t;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return take_start_s[a] < take_start_s[b]; });
  for (int i = 0; i < takes; ++i) position[order[i]] = i;

  // Bound per anchor: members of its set have offsets within the drift over the span of its own.
  double lo = INFINITY, hi = -INFINITY;
  for (const auto& c : candidates) lo = std::min(lo, take_start_s[c.take]), hi = std::max(hi, take_start_s[c.take]);
  std::vector<std::pair<double, int>> offsets;
  for (int k = 0; k < count; ++k) offsets.push_back({candidates[k].audio_s - start(k), k});
  std::sort(offsets.begin(), offsets.end());
  std::vector<std::pair<int, int>> anchors;  // (bound, candidate)
  for (std::size_t i = 0, a = 0, b = 0; i < offsets.size(); ++i) {
    while (offsets[i].first - offsets[a].first > allowed(hi - lo)) ++a;
    while (b < offsets.size() && offsets[b].first - offsets[i].first <= allowed(hi - lo)) ++b;
    anchors.push_back({static_cast<int>(b - a), offsets[i].second});
  }
  std::stable_sort(anchors.begin(), anchors.end(), [](const auto& x, const auto& y) { return x.first > y.first; });

  // Grows the set of `anchor`: outwards in tracker time, each take's candidate nearest the time
  // its nearest member predicts, if it agrees with that member and with the anchor.
  std::vector<int> take_stamp(take_start_s.size(), -1), capture_stamp(static_cast<std::size_t>(captures), -1);
  const auto grow = [&](int anchor, std::vector<int>& members) {
    members.assign(1, anchor);
    take_stamp[candidates[anchor].take] = capture_stamp[candidates[anchor].capture] = anchor;
    const double anchor_t = start(anchor), anchor_a = candidates[anchor].audio_s;
    int left = position[candidates[anchor].take] - 1, right = left + 2;
    int edge[2] = {anchor, anchor};  // the outermost members below and above
    while (left >= 0 || right < takes) {
      const bool go_left = right >= takes || (left >= 0 && anchor_t - take_start_s[order[left]] <= take_start_s[order[right]] - anchor_t);
      const int t = go_left ? order[left--] : order[right++];
      if (take_stamp[t] == anchor || by_take[t].empty()) continue;
      const int near = edge[go_left ? 0 : 1];
      const double dt_near = take_start_s[t] - start(near), dt_anchor = take_start_s[t] - anchor_t;
      const double predicted = candidates[near].audio_s + dt_near;
      auto it = std::lower_bound(by_take[t].begin(), by_take[t].end(), predicted - allowed(dt_near),
                                 [&](int k, double a) { return candidates[k].audio_s < a; });
      int best = -1;
      for (; it != by_take[t].end() && candidates[*it].audio_s <= predicted + allowed(dt_near); ++it) {
        const MatchCandidate& c = candidates[*it];
        if (std::abs(c.audio_s - anchor_a - dt_anchor) > allowed(dt_anchor)) continue;
        if (rule.one_take_per_capture && capture_stamp[c.capture] == anchor) continue;
        if (best < 0 || std::abs(c.audio_s - predicted) < std::abs(candidates[best].audio_s - predicted)) best = *it;
      }
      if (best < 0) continue;
      members.push_back(best);
      take_stamp[t] = capture_stamp[candidates[best].capture] = anchor;
      edge[go_left ? 0 : 1] = best;
    }
  };

  // Best sets: the first fixes every take's choice; an equally good one that disagrees makes rivals.
  int best_score = -1;
  std::vector<int> choice(take_start_s.size(), -1), this_choice(take_start_s.size()), members, in_best(candidates.size(), 0);
  const bool has_preferred = rule.preferred_take >= 0 && !by_take[rule.preferred_take].empty();
  for (std::size_t n = 0; n < anchors.size(); ++n) {
    if ((n & 255) == 0) job.ThrowIfCancelled();
    const auto [bound, anchor] = anchors[n];
    if (2 * bound + (has_preferred ? 1 : 0) < best_score) break;
    if (in_best[anchor]) continue;  // it would grow the same set again
    grow(anchor, members);
    int score = 2 * static_cast<int>(members.size());
    for (int k : members) score += candidates[k].take == rule.preferred_take ? 1 : 0;
    if (score < best_score) continue;
    std::fill(this_choice.begin(), this_choice.end(), -1);
    for (int k : members) this_choice[candidates[k].take] = k;
    if (score > best_score) {
      best_score = score;
      choice = this_choice;
      for (auto& r : match.rivals) r.clear();
      std::fill(in_best.begin(), in_best.end(), 0);
    }
    for (int t = 0; t < takes; ++t) {
      auto& r = match.rivals[t];
      if (this_choice[t] == choice[t]) continue;
      if (r.empty()) r.push_back(choice[t]);
      if (std::find(r.begin(), r.end(), this_choice[t]) == r.end()) r.push_back(this_choice[t]);
    }
    for (int k : members) in_best[k] = 1;
  }
  for (int t = 0; t < takes; ++t) match.chosen[t] = match.rivals[t].empty() ? choice[t] : -1;
  return match;
}

}  // namespace facecap::prep
