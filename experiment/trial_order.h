#pragma once
// The order in which one listener sees the stimuli: every stimulus exactly `repetitions` times,
// shuffled by a seeded Fisher–Yates draw under the constraint that no emotion follows itself when
// any arrangement allows it (docs/experiment.md, "Orders"). The generator is specified here
// (splitmix64, rejection-sampled bounded draws), not borrowed from the standard library, whose
// distributions differ between implementations: an order is the same on every machine.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace facecap::experiment {

// splitmix64: a 64-bit state, one multiply-xorshift output per step.
class OrderRng {
 public:
  explicit OrderRng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next();
  // Uniform in [0, n) for n >= 1, by rejection (no modulo bias).
  std::uint64_t Below(std::uint64_t n);

 private:
  std::uint64_t state_;
};

// The seed of listener `index` (0-based) of an experiment seeded `seed`: independent streams.
std::uint64_t ListenerSeed(std::uint64_t seed, int index);

// Whether `counts` (items left per emotion, total `n`) can be arranged with no emotion twice in a
// row and the first not `previous` (-1: no constraint): every count <= ceil(n/2) and
// counts[previous] <= floor(n/2).
bool CanArrangeWithoutRepeats(const std::vector<int>& counts, int previous);

// Stimulus indices 0 … emotion_of.size()−1, each `repetitions` times. Position by position, an
// item is drawn uniformly (Fisher–Yates) among the remaining ones whose emotion differs from the
// previous one and leaves the rest arrangeable; when no arrangement without repeats exists (one
// emotion dominates) the most frequent other emotion is taken, so repeats are as few as can be.
// emotion_of[i] is stimulus i's emotion as a small integer. Throws Error for no stimuli or repetitions < 1.
std::vector<int> BalancedOrder(const std::vector<int>& emotion_of, int repetitions, std::uint64_t seed);

// orders/<listener>.csv: "trial,stimulus" then one row per trial (1-based), written atomically.
void WriteOrder(const std::filesystem::path& path, const std::vector<std::string>& stimulus_ids);
// Throws IoError when unreadable, FormatError naming the file and the line for a wrong header,
// a trial number out of sequence or a stimulus not in `known`.
std::vector<std::string> ReadOrder(const std::filesystem::path& path, const std::vector<std::string>& known);

}  // namespace facecap::experiment
