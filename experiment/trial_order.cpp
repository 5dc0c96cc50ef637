#include "experiment/trial_order.h"

#include <algorithm>

#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::experiment {

std::uint64_t OrderRng::Next() {
  std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t OrderRng::Below(std::uint64_t n) {
  // Accept only draws below the largest multiple of n, so every residue is equally likely.
  const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n + 1) % n;
  std::uint64_t draw = Next();
  while (draw > limit) draw = Next();
  return draw % n;
}

std::uint64_t ListenerSeed(std::uint64_t seed, int index) {
  OrderRng mix(seed ^ (0xd1b54a32d192ed03ULL * static_cast<std::uint64_t>(index + 1)));
  return mix.Next();
}

bool CanArrangeWithoutRepeats(const std::vector<int>& counts, int previous) {
  int n = 0;
  for (int c : counts) n += c;
  for (int c : counts)
    if (c > (n + 1) / 2) return false;
  // Putting `previous` in front must leave an arrangement: its count + 1 within ceil((n+1)/2).
  return previous < 0 || counts[static_cast<std::size_t>(previous)] <= n / 2;
}

std::vector<int> BalancedOrder(const std::vector<int>& emotion_of, int repetitions, std::uint64_t seed) {
  if (emotion_of.empty()) throw Error("an order needs at least one stimulus");
  if (repetitions < 1) throw Error("an order needs repetitions >= 1, not " + std::to_string(repetitions));
  const int emotions = *std::max_element(emotion_of.begin(), emotion_of.end()) + 1;
  std::vector<int> remaining;  // stimulus indices still to place
  std::vector<int> counts(static_cast<std::size_t>(emotions), 0);
  for (int r = 0; r < repetitions; ++r)
    for (std::size_t i = 0; i < emotion_of.size(); ++i) {
      remaining.push_back(static_cast<int>(i));
      ++counts[static_cast<std::size_t>(emotion_of[i])];
    }
  OrderRng rng(seed);
  std::vector<int> order, eligible;
  int previous = -1;
  while (!remaining.empty()) {
    // The strictest rule that still has candidates: no repeat and the rest arrangeable; else (no
    // arrangement without repeats is left) no repeat now, taking the most frequent other emotion
    // so its runs are split as often as possible and repeats stay at their minimum; else anything.
    int most_other = 0;
    for (std::size_t e = 0; e < counts.size(); ++e)
      if (static_cast<int>(e) != previous) most_other = std::max(most_other, counts[e]);
    for (int rule = 0; rule < 3; ++rule) {
      eligible.clear();
      for (std::size_t k = 0; k < remaining.size(); ++k) {
        const int e = emotion_of[static_cast<std::size_t>(remaining[k])];
        if (rule < 2 && e == previous) continue;
        if (rule == 1 && counts[static_cast<std::size_t>(e)] < most_other) continue;
        if (rule == 0) {
          --counts[static_cast<std::size_t>(e)];
          const bool ok = CanArrangeWithoutRepeats(counts, e);
          ++counts[static_cast<std::size_t>(e)];
          if (!ok) continue;
        }
        eligible.push_back(static_cast<int>(k));
      }
      if (!eligible.empty()) break;
    }
    const int pick = eligible[static_cast<std::size_t>(rng.Below(eligible.size()))];
    const int stimulus = remaining[static_cast<std::size_t>(pick)];
    // Fisher–Yates: the drawn item leaves the pool by a swap with the last.
    std::swap(remaining[static_cast<std::size_t>(pick)], remaining.back());
    remaining.pop_back();
    previous = emotion_of[static_cast<std::size_t>(stimulus)];
    --counts[static_cast<std::size_t>(previous)];
    order.push_back(stimulus);
  }
  return order;
}

void WriteOrder(const std::filesystem::path& path, const std::vector<std::string>& stimulus_ids) {
  std::string text = "trial,stimulus\n";
  for (std::size_t i = 0; i < stimulus_ids.size(); ++i) text += std::to_string(i + 1) + "," + stimulus_ids[i] + "\n";
  std::filesystem::create_directories(path.parent_path());
  io::WriteFileAtomically(path, text);
}

std::vector<std::string> ReadOrder(const std::filesystem::path& path, const std::vector<std::string>& known) {
  const std::string bytes = io::ReadFileBytes(path);
  io::LineReader lines(bytes);
  std::string_view line;
  if (!lines.Next(line) || io::Trim(io::StripUtf8Bom(line)) != "trial,stimulus")
    throw FormatError::AtLine(path.string(), 1, "the header \"trial,stimulus\"");
  std::vector<std::string> order;
  std::vector<std::string_view> fields;
  while (lines.Next(line)) {
    if (io::Trim(line).empty()) continue;
    io::SplitInto(line, ',', fields);
    std::int64_t trial = 0;
    if (fields.size() != 2 || !io::ParseInt64(fields[0], trial))
      throw FormatError::AtLine(path.string(), lines.line_number(), "\"<trial>,<stimulus id>\"");
    if (trial != static_cast<std::int64_t>(order.size()) + 1)
      throw FormatError::AtLine(path.string(), lines.line_number(), "trial " + std::to_string(order.size() + 1) + " (trials in sequence)");
    const std::string id(io::Trim(fields[1]));
    if (std::find(known.begin(), known.end(), id) == known.end())
      throw FormatError::AtLine(path.string(), lines.line_number(), "a stimulus of design.json, not \"" + id + "\"");
    order.push_back(id);
  }
  if (order.empty()) throw FormatError::AtLine(path.string(), lines.line_number(), "at least one trial");
  return order;
}

}  // namespace facecap::experiment
