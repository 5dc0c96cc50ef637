#include "sim/phone_timing.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "core/error.h"
#include "core/options.h"

namespace facecap::sim {
namespace {

constexpr const char* kOwner = "phone_timing";

bool IsVowelClassName(const std::string& name) {
  // The vowel classes of the viseme tables (data/visemes/), as the articulation counts them.
  static const char* vowels[] = {"II", "IE", "EE", "YY", "UH", "OE", "UU", "OU", "AO", "AA", "A", "SCHWA"};
  for (const char* vowel : vowels)
    if (name == vowel) return true;
  return false;
}

// A mean-one log-normal factor: exp(σε − σ²/2), ε standard normal clipped at ±3.
double LogNormal(double sd, std::normal_distribution<double>& normal, std::mt19937_64& rng) {
  return std::exp(sd * std::clamp(normal(rng), -3.0, 3.0) - 0.5 * sd * sd);
}

// Input time `t` of the utterance (espeak's) on the drawn clock: linear within each phone.
double MapTime(const std::vector<double>& from, const std::vector<double>& to, double t) {
  if (t <= from.front()) return to.front() + (t - from.front());
  if (t >= from.back()) return to.back() + (t - from.back());
  const auto it = std::upper_bound(from.begin(), from.end(), t);
  const std::size_t k = static_cast<std::size_t>(it - from.begin()) - 1;
  return to[k] + (t - from[k]) * (to[k + 1] - to[k]) / (from[k + 1] - from[k]);
}

}  // namespace

void PhoneTimingOptions::Check() const {
  auto in = [](double value, double lo, double hi) { return std::isfinite(value) && value >= lo && value <= hi; };
  CheckOption(in(phone_sd, 0, 1), kOwner, "phone_sd", phone_sd, "must be in [0, 1]");
  CheckOption(in(pause_sd, 0, 1.5), kOwner, "pause_sd", pause_sd, "must be in [0, 1.5]");
  CheckOption(in(stressed_vowel, 0.5, 2), kOwner, "stressed_vowel", stressed_vowel, "must be in [0.5, 2]");
  CheckOption(in(unstressed_vowel, 0.3, 2), kOwner, "unstressed_vowel", unstressed_vowel, "must be in [0.3, 2]");
  CheckOption(in(final_min, 0.5, 3), kOwner, "final_min", final_min, "must be in [0.5, 3]");
  CheckOption(in(final_max, final_min, 3), kOwner, "final_max", final_max, "must be in [final_min, 3]");
  CheckOption(in(tempo_sd, 0, 0.5), kOwner, "tempo_sd", tempo_sd, "must be in [0, 0.5]");
  CheckOption(in(tempo_tau_s, 0.05, 10), kOwner, "tempo_tau_s", tempo_tau_s, "must be in [0.05, 10]");
  CheckOption(in(min_phone_s, 0.001, 0.05), kOwner, "min_phone_s", min_phone_s, "must be in [0.001, 0.05]");
  CheckOption(in(wsola_window_s, 0.005, 0.1), kOwner, "wsola_window_s", wsola_window_s, "must be in [0.005, 0.1]");
  CheckOption(in(wsola_search_s, 0, wsola_window_s), kOwner, "wsola_search_s", wsola_search_s,
              "must be in [0, wsola_window_s]");
}

const core::OptionTable<PhoneTimingOptions>& PhoneTimingOptionTable() {
  static const core::OptionTable<PhoneTimingOptions> table = [] {
    using O = PhoneTimingOptions;
    core::OptionTable<O> t(kOwner);
    t.Add("enabled", &O::enabled, "--phone-timing",
          "Realistic actor: phone durations of its own (log-normal per phone, stress, phrase-final lengthening, "
          "tempo drift), the audio time-stretched to them (--no-phone-timing: espeak's durations at the rate)");
    t.Add("phone_sd", &O::phone_sd, "--phone-sd", "σ of each phone's log duration around espeak's").AtLeast(0).AtMost(1);
    t.Add("pause_sd", &O::pause_sd, "--pause-sd", "σ of each pause's log duration").AtLeast(0).AtMost(1.5);
    t.Add("stressed_vowel", &O::stressed_vowel, "--stressed-vowel", "Stressed vowels' durations × this")
        .AtLeast(0.5).AtMost(2);
    t.Add("unstressed_vowel", &O::unstressed_vowel, "--unstressed-vowel", "Unstressed vowels' durations × this")
        .AtLeast(0.3).AtMost(2);
    t.Add("final_min", &O::final_min, "--final-lengthening-min",
          "The last stressed syllable before a pause is lengthened by at least this").AtLeast(0.5).AtMost(3);
    t.Add("final_max", &O::final_max, "--final-lengthening-max", "… and at most this").AtLeast(0.5).AtMost(3);
    t.Add("tempo_sd", &O::tempo_sd, "--tempo-sd", "σ of the tempo's drift within an utterance (log)")
        .AtLeast(0).AtMost(0.5);
    t.Add("tempo_tau_s", &O::tempo_tau_s, "--tempo-tau", "Correlation time of that drift").Unit("s")
        .AtLeast(0.05).AtMost(10);
    t.Add("min_phone_s", &O::min_phone_s, "--min-phone", "No phone is made shorter than this").Unit("s")
        .AtLeast(0.001).AtMost(0.05);
    t.Add("wsola_window_s", &O::wsola_window_s, "--wsola-window", "Window of the audio's time stretch (WSOLA)")
        .Unit("s").AtLeast(0.005).AtMost(0.1);
    t.Add("wsola_search_s", &O::wsola_search_s, "--wsola-search",
          "How far the time stretch may move a frame to continue the waveform").Unit("s").AtLeast(0).AtMost(0.1);
    return t;
  }();
  return table;
}

std::vector<PhoneKind> ClassifyPhones(const core::SpokenUtterance& utterance, const core::VisemeMap& visemes) {
  std::vector<PhoneKind> kinds(utterance.phones.size(), PhoneKind::kConsonant);
  std::vector<bool> seen_vowel(utterance.words.size(), false);
  for (std::size_t k = 0; k < utterance.phones.size(); ++k) {
    const core::SpokenPhone& phone = utterance.phones[k];
    if (phone.phone == "_") {
      kinds[k] = PhoneKind::kPause;
      continue;
    }
    const std::optional<int> viseme = visemes.Lookup(core::PhoneSet::kEspeakSwedish, phone.phone);
    if (!viseme) throw Error("phone timing: phone " + std::to_string(k) + " \"" + phone.phone + "\" of \"" +
                             utterance.text + "\" is not in the viseme map; expected an espeak-sv phone");
    if (!IsVowelClassName(visemes.class_name(*viseme))) continue;
    kinds[k] = PhoneKind::kUnstressedVowel;
    const int w = phone.word_index;
    if (w < 0 || static_cast<std::size_t>(w) >= utterance.words.size() || seen_vowel[static_cast<std::size_t>(w)]) continue;
    seen_vowel[static_cast<std::size_t>(w)] = true;
    if (utterance.words[static_cast<std::size_t>(w)].label.size() > 3) kinds[k] = PhoneKind::kStressedVowel;
  }
  return kinds;
}

PhoneTiming DrawPhoneTiming(const core::SpokenUtterance& utterance, const core::VisemeMap& visemes, double rate_factor,
                            const PhoneTimingOptions& options, std::mt19937_64& rng) {
  options.Check();
  CheckOption(std::isfinite(rate_factor) && rate_factor > 0, kOwner, "rate_factor", rate_factor, "must be > 0");
  const std::vector<PhoneKind> kinds = ClassifyPhones(utterance, visemes);
  const std::size_t n = utterance.phones.size();
  PhoneTiming timing;
  timing.applied = true;
  timing.rate_hz = utterance.rate_hz;
  timing.phones.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    PhoneDuration& d = timing.phones[k];
    d.phone = utterance.phones[k].phone;
    d.kind = kinds[k];
    d.espeak_s = utterance.phones[k].end_s - utterance.phones[k].start_s;
    d.rate = 1.0 / rate_factor;
    d.stress = d.kind == PhoneKind::kStressedVowel ? options.stressed_vowel
               : d.kind == PhoneKind::kUnstressedVowel ? options.unstressed_vowel : 1.0;
  }
  // Phrases end at every pause after speech and at the utterance's end. Their last stressed
  // vowel (else their last vowel) and the rest of its word are lengthened by one draw.
  std::uniform_real_distribution<double> uniform01(0.0, 1.0);
  std::size_t phrase_start = 0;
  for (std::size_t end = 0; end <= n; ++end) {
    if (end < n && kinds[end] != PhoneKind::kPause) continue;
    std::optional<std::size_t> nucleus;
    for (std::size_t k = phrase_start; k < end; ++k)
      if (kinds[k] == PhoneKind::kStressedVowel) nucleus = k;
    if (!nucleus)
      for (std::size_t k = phrase_start; k < end; ++k)
        if (kinds[k] == PhoneKind::kUnstressedVowel) nucleus = k;
    if (nucleus) {
      const double factor = options.final_min + (options.final_max - options.final_min) * uniform01(rng);
      const int word = utterance.phones[*nucleus].word_index;
      for (std::size_t k = *nucleus; k < end && (k == *nucleus || utterance.phones[k].word_index == word); ++k) {
        timing.phones[k].phrase_final = true;
        timing.phones[k].final = factor;
      }
    }
    phrase_start = end + 1;
  }
  // Tempo: an Ornstein-Uhlenbeck process sampled at each phone, stationary from the first one.
  std::normal_distribution<double> normal(0.0, 1.0);
  double log_tempo = options.tempo_sd * normal(rng);
  for (std::size_t k = 0; k < n; ++k) {
    if (k > 0) {
      const double rho = std::exp(-timing.phones[k - 1].espeak_s / options.tempo_tau_s);
      log_tempo = rho * log_tempo + options.tempo_sd * std::sqrt(1 - rho * rho) * normal(rng);
    }
    timing.phones[k].tempo = std::exp(log_tempo - 0.5 * options.tempo_sd * options.tempo_sd);
  }
  for (PhoneDuration& d : timing.phones)
    d.random = LogNormal(d.kind == PhoneKind::kPause ? options.pause_sd : options.phone_sd, normal, rng);
  // On whole samples, as espeak's boundaries are; never shorter than min_phone_s (or espeak's own).
  double drawn_end = 0.0;
  std::int64_t previous = 0;
  for (PhoneDuration& d : timing.phones) {
    const double floor_s = std::min(d.espeak_s, options.min_phone_s);
    drawn_end += std::max(floor_s, d.espeak_s * d.rate * d.stress * d.final * d.tempo * d.random);
    const std::int64_t boundary = std::max<std::int64_t>(previous + 1, std::llround(drawn_end * utterance.rate_hz));
    d.drawn_s = static_cast<double>(boundary - previous) / utterance.rate_hz;
    previous = boundary;
  }
  return timing;
}

void ApplyPhoneTiming(const PhoneTiming& timing, const PhoneTimingOptions& options, core::SpokenUtterance& utterance) {
  if (timing.phones.size() != utterance.phones.size() || timing.rate_hz != utterance.rate_hz)
    throw Error("phone timing: drawn for " + std::to_string(timing.phones.size()) + " phones at " +
                std::to_string(timing.rate_hz) + " Hz but \"" + utterance.text + "\" has " +
                std::to_string(utterance.phones.size()) + " at " + std::to_string(utterance.rate_hz) + " Hz");
  if (utterance.phones.empty()) return;
  const double rate = utterance.rate_hz;
  std::vector<std::int64_t> in_bounds{0}, out_bounds{0};
  std::vector<double> from{0.0}, to{0.0};
  for (std::size_t k = 0; k < timing.phones.size(); ++k) {
    in_bounds.push_back(std::llround(utterance.phones[k].end_s * rate));
    out_bounds.push_back(out_bounds.back() + std::llround(timing.phones[k].drawn_s * rate));
    from.push_back(utterance.phones[k].end_s);
    to.push_back(static_cast<double>(out_bounds.back()) / rate);
  }
  in_bounds.back() = static_cast<std::int64_t>(utterance.audio.size());
  utterance.audio = StretchSegments(utterance.audio, rate, in_bounds, out_bounds, options.Stretch());
  for (std::size_t k = 0; k < utterance.phones.size(); ++k) {
    utterance.phones[k].start_s = to[k];
    utterance.phones[k].end_s = to[k + 1];
  }
  for (core::Interval& word : utterance.words) {
    word.start_s = MapTime(from, to, word.start_s);
    word.end_s = MapTime(from, to, word.end_s);
  }
}

std::string PhoneTimingCsv(const PhoneTiming& timing, double offset_s) {
  std::string csv =
      "index,kind,phrase_final,espeak_start_s,espeak_end_s,start_s,end_s,espeak_s,drawn_s,rate,stress,final,tempo,"
      "random\n";
  double espeak_start = offset_s, start = offset_s;
  char row[512];
  for (std::size_t k = 0; k < timing.phones.size(); ++k) {
    const PhoneDuration& d = timing.phones[k];
    std::snprintf(row, sizeof row, "%zu,%d,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", k,
                  static_cast<int>(d.kind), d.phrase_final ? 1 : 0, espeak_start, espeak_start + d.espeak_s, start,
                  start + d.drawn_s, d.espeak_s, d.drawn_s, d.rate, d.stress, d.final, d.tempo, d.random);
    csv += row;
    espeak_start += d.espeak_s;
    start += d.drawn_s;
  }
  return csv;
}

}  // namespace facecap::sim
