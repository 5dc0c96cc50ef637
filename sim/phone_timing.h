#pragma once
// The realistic actor's phone durations (docs/simulator.md, "The sound's own durations"). espeak-ng
// times its phones by rule; a speaker does not. Per utterance the actor draws a duration for every
// phone espeak spoke, from espeak's own (synthesised at the emotion's tempo) times:
//   rate    1 / the utterance's speaking-rate factor (emotion draw × the day's, sim/actor_realistic.h);
//   stress  stressed vowels × stressed_vowel, unstressed vowels × unstressed_vowel (Swedish stress on
//           the first vowel of every word of more than three letters, as the articulation has it);
//   final   the last stressed syllable before every pause and before the end (its vowel and the rest
//           of its word) × U[final_min, final_max], one draw per phrase;
//   tempo   exp of a slow Ornstein-Uhlenbeck process in log duration (σ tempo_sd, correlation time
//           tempo_tau_s along espeak's time): the speaker speeds up and slows down within a sentence;
//   random  log-normal per phone, σ phone_sd (pauses: pause_sd, they vary most), clipped at 3 σ.
// The log-normal factors are mean-one (exp(σε − σ²/2)). Then ApplyPhoneTiming time-stretches the
// audio, phone by phone, with WSOLA (sim/time_stretch.h) and moves the phones and words onto the new
// times, so the truth phones, the words, the aligner's input and the gestures' clock all follow.
#include <random>
#include <string>
#include <vector>

#include "core/option_table.h"
#include "core/speech/espeak_frontend.h"
#include "core/speech/viseme_map.h"
#include "sim/time_stretch.h"

namespace facecap::sim {

struct PhoneTimingOptions {
  bool enabled = true;             // false: espeak's durations scaled by the rate (as before issue 18)
  double phone_sd = 0.20;          // σ of a phone's log-duration departure from espeak's
  double pause_sd = 0.40;          // … of a pause's
  double stressed_vowel = 1.10;    // stressed vowels × this
  double unstressed_vowel = 0.88;  // unstressed vowels × this (reduction)
  double final_min = 1.30, final_max = 1.50;  // phrase-final lengthening of the last stressed syllable
  double tempo_sd = 0.08;          // σ of the within-utterance tempo (log)
  double tempo_tau_s = 0.6;        // its correlation time
  double min_phone_s = 0.015;      // no phone drawn shorter than this (or than espeak's, when shorter)
  double wsola_window_s = 0.025;   // the time stretch's Hann window (sim/time_stretch.h)
  double wsola_search_s = 0.010;   // … and its search range
  // Throws OptionsError naming the field ("phone_timing.final_max = 1.2 must be >= final_min").
  void Check() const;
  TimeStretchOptions Stretch() const { return {wsola_window_s, wsola_search_s}; }
};

// The one description of these options: `facecap simulate` flags and docs/simulator.md.
const core::OptionTable<PhoneTimingOptions>& PhoneTimingOptionTable();

enum class PhoneKind { kConsonant = 0, kUnstressedVowel = 1, kStressedVowel = 2, kPause = 3 };

struct PhoneDuration {
  std::string phone;
  PhoneKind kind = PhoneKind::kConsonant;
  bool phrase_final = false;      // in the last stressed syllable before a pause or the end
  double espeak_s = 0.0;          // espeak's duration
  double rate = 1.0, stress = 1.0, final = 1.0, tempo = 1.0, random = 1.0;  // the factors drawn
  double drawn_s = 0.0;           // espeak_s × the factors (floored at min_phone_s), on whole samples
};

struct PhoneTiming {
  bool applied = false;
  double rate_hz = 0.0;             // the audio's sample rate
  std::vector<PhoneDuration> phones;  // one per phone of the utterance, in order
};

// Vowel/consonant/pause and stress of every phone of `utterance` (vowels are the phones whose
// viseme class is a vowel's). Throws Error naming a phone the viseme map does not know.
std::vector<PhoneKind> ClassifyPhones(const core::SpokenUtterance& utterance, const core::VisemeMap& visemes);

// Draws the utterance's durations (see the top of this file). `rate_factor` > 0: speaking rate × this.
PhoneTiming DrawPhoneTiming(const core::SpokenUtterance& utterance, const core::VisemeMap& visemes, double rate_factor,
                            const PhoneTimingOptions& options, std::mt19937_64& rng);

// Moves `utterance` onto `timing` (drawn for it): audio time-stretched per phone, phone boundaries
// at the drawn durations, words over their phones' new times. Throws Error when `timing` does not
// match the utterance's phones.
void ApplyPhoneTiming(const PhoneTiming& timing, const PhoneTimingOptions& options, core::SpokenUtterance& utterance);

// truth/<take>/phone_timing.csv (docs/session-layout.md): one row per phone, in the order of the
// utterance's phones; times in take time (the utterance starts at `offset_s`).
std::string PhoneTimingCsv(const PhoneTiming& timing, double offset_s);

}  // namespace facecap::sim
