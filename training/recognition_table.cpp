#include "training/recognition_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace facecap::train {
namespace {

std::size_t IndexOf(const std::vector<std::string>& names, const std::string& name) {
  return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
}

RecognitionRow MakeRow(std::string emotion, std::int64_t trials, std::int64_t correct, double chance, bool answerable) {
  RecognitionRow row;
  row.emotion = std::move(emotion);
  row.trials = trials;
  row.correct = correct;
  row.rate = trials > 0 ? static_cast<double>(correct) / static_cast<double>(trials) : 0.0;
  row.ci95 = WilsonInterval(correct, trials);
  row.p_chance = BinomialUpperTail(correct, trials, chance);
  row.answerable = answerable;
  return row;
}

nlohmann::json RowToJson(const RecognitionRow& row) {
  return {{"emotion", row.emotion},       {"trials", row.trials},         {"correct", row.correct},
          {"rate", row.rate},             {"ci95_low", row.ci95.low},     {"ci95_high", row.ci95.high},
          {"p_chance", row.p_chance},     {"answerable", row.answerable}};
}

}  // namespace

ConfidenceInterval WilsonInterval(std::int64_t successes, std::int64_t trials, double z) {
  if (successes < 0 || successes > trials) throw Error("Wilson interval: " + std::to_string(successes) + " successes of " + std::to_string(trials));
  if (trials == 0) return {0.0, 1.0};
  const double n = static_cast<double>(trials), p = static_cast<double>(successes) / n, z2 = z * z;
  const double centre = (p + z2 / (2 * n)) / (1 + z2 / n);
  const double half = z / (1 + z2 / n) * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
  // At 0 or n successes the bound is exactly 0 or 1; clamping removes rounding's last bit.
  return {successes == 0 ? 0.0 : std::max(0.0, centre - half), successes == trials ? 1.0 : std::min(1.0, centre + half)};
}

double BinomialUpperTail(std::int64_t k, std::int64_t n, double p) {
  if (n < 0 || k < 0 || k > n || !(p >= 0 && p <= 1))
    throw Error("binomial tail: k = " + std::to_string(k) + ", n = " + std::to_string(n) + ", p = " + std::to_string(p));
  if (k == 0) return 1.0;
  if (p == 0) return 0.0;
  if (p == 1) return 1.0;
  const double lp = std::log(p), lq = std::log1p(-p), nd = static_cast<double>(n);
  const double lgn = std::lgamma(nd + 1);
  // log of each term, then a log-sum-exp around the largest so small tails keep their digits.
  std::vector<double> terms;
  terms.reserve(static_cast<std::size_t>(n - k + 1));
  for (std::int64_t i = k; i <= n; ++i) {
    const double id = static_cast<double>(i);
    terms.push_back(lgn - std::lgamma(id + 1) - std::lgamma(nd - id + 1) + id * lp + (nd - id) * lq);
  }
  const double top = *std::max_element(terms.begin(), terms.end());
  double sum = 0.0;
  for (double t : terms) sum += std::exp(t - top);
  return std::min(1.0, std::exp(top) * sum);
}

std::int64_t RecognitionTable::Count(const std::string& emotion, const std::string& category) const {
  const std::size_t r = IndexOf(emotions, emotion), c = IndexOf(categories, category);
  return r < emotions.size() && c < categories.size() ? counts[r][c] : 0;
}

RecognitionTable MakeRecognitionTable(const std::vector<std::string>& truth, const std::vector<std::string>& chosen,
                                      const std::vector<std::string>& emotions, const std::vector<std::string>& categories) {
  if (truth.size() != chosen.size())
    throw Error("recognition table: " + std::to_string(truth.size()) + " stimuli but " + std::to_string(chosen.size()) + " answers");
  if (categories.size() < 2) throw Error("recognition table: a forced choice needs at least 2 answer categories");
  RecognitionTable table;
  table.emotions = emotions;
  table.categories = categories;
  table.chance = 1.0 / static_cast<double>(categories.size());
  table.counts.assign(emotions.size(), std::vector<std::int64_t>(categories.size(), 0));
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const std::size_t r = IndexOf(emotions, truth[i]), c = IndexOf(categories, chosen[i]);
    if (r == emotions.size()) throw Error("recognition table: stimulus emotion \"" + truth[i] + "\" is not one of the design's emotions");
    if (c == categories.size()) throw Error("recognition table: answer \"" + chosen[i] + "\" is not one of the answer categories");
    ++table.counts[r][c];
  }
  std::int64_t all = 0, all_correct = 0;
  for (std::size_t r = 0; r < emotions.size(); ++r) {
    std::int64_t trials = 0;
    for (std::int64_t count : table.counts[r]) trials += count;
    const std::size_t c = IndexOf(categories, emotions[r]);
    const bool answerable = c < categories.size();
    const std::int64_t correct = answerable ? table.counts[r][c] : 0;
    table.rows.push_back(MakeRow(emotions[r], trials, correct, table.chance, answerable));
    all += trials;
    all_correct += correct;
  }
  table.overall = MakeRow("all", all, all_correct, table.chance, true);
  return table;
}

nlohmann::json TableToJson(const RecognitionTable& table) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : table.rows) rows.push_back(RowToJson(row));
  return {{"emotions", table.emotions}, {"categories", table.categories}, {"confusion", table.counts},
          {"chance", table.chance},     {"per_emotion", rows},            {"overall", RowToJson(table.overall)}};
}

std::string FormatTable(const RecognitionTable& table, const std::string& title) {
  std::string text = title + "\n";
  char cell[160];
  std::snprintf(cell, sizeof cell, "  %-12s", "shown \\ chosen");
  text += cell;
  for (const auto& category : table.categories) {
    std::snprintf(cell, sizeof cell, " %9s", category.c_str());
    text += cell;
  }
  text += "\n";
  for (std::size_t r = 0; r < table.emotions.size(); ++r) {
    std::snprintf(cell, sizeof cell, "  %-14s", table.emotions[r].c_str());
    text += cell;
    for (std::int64_t count : table.counts[r]) {
      std::snprintf(cell, sizeof cell, " %9lld", static_cast<long long>(count));
      text += cell;
    }
    text += "\n";
  }
  std::snprintf(cell, sizeof cell, "  %-14s %7s %8s %17s %11s   (chance %.1f %%)\n", "emotion", "right", "rate", "95 % CI (Wilson)",
                "p (chance)", 100 * table.chance);
  text += cell;
  auto add_row = [&](const RecognitionRow& row) {
    std::snprintf(cell, sizeof cell, "  %-14s %3lld/%-3lld %7.1f %% %7.1f–%5.1f %% %11.3g%s\n", row.emotion.c_str(),
                  static_cast<long long>(row.correct), static_cast<long long>(row.trials), 100 * row.rate, 100 * row.ci95.low,
                  100 * row.ci95.high, row.p_chance, row.answerable ? "" : "  (not an answer category)");
    text += cell;
  };
  for (const auto& row : table.rows) add_row(row);
  add_row(table.overall);
  return text;
}

}  // namespace facecap::train
