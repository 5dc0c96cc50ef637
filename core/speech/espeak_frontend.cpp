#include "core/speech/espeak_frontend.h"

#include <espeak-ng/speak_lib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <optional>

#include "core/error.h"
#include "core/options.h"

namespace facecap::core {
namespace {

// espeak-ng keeps one global engine; this mutex guards it and the state below.
std::mutex& EngineMutex() {
  static std::mutex mutex;
  return mutex;
}

struct Engine {
  bool tried = false;
  int rate_hz = 0;
  std::string failure;  // non-empty when initialisation failed; repeated to every later caller
};

Engine& TheEngine() {
  static Engine engine;
  return engine;
}

// One raw phone event, positioned in samples.
struct RawPhone {
  std::string phone;
  long start_sample = 0;
  int word_index = -1;
};

struct RawWord {
  int text_position = 0;  // espeak: 1-based index of the word's first character (code point)
  int length = 0;         // in characters
  long start_sample = 0;
};

// What the synth callback collects for one Speak() call.
struct Collector {
  int rate_hz = 0;
  std::vector<short> samples;
  std::vector<RawPhone> phones;
  std::vector<RawWord> words;
};

// Where the synth callback stores what it receives; set only in the synthesis child (see
// SynthesiseInChild). A global rather than espeak's user_data, because the callback may receive
// samples without an event list to carry it.
Collector* active_collector = nullptr;

long EventSample(const espeak_EVENT& event, int rate_hz) {
  // audio_position is whole milliseconds; `sample` (documented "internal use") is the exact sample
  // count in espeak-ng 1.5x. Use it only while it agrees with audio_position, so a library whose
  // `sample` means something else falls back to millisecond resolution.
  const double from_ms = event.audio_position * 1e-3 * rate_hz;
  if (event.sample >= 0 && std::abs(event.sample - from_ms) <= 2e-3 * rate_hz) return event.sample;
  return std::lround(from_ms);
}

int SynthCallback(short* wav, int count, espeak_EVENT* events) {
  Collector* collector = active_collector;
  if (!collector) return 0;
  if (wav && count > 0) collector->samples.insert(collector->samples.end(), wav, wav + count);
  if (!events) return 0;
  for (const espeak_EVENT* event = events; event->type != espeakEVENT_LIST_TERMINATED; ++event) {
    if (event->type == espeakEVENT_WORD) {
      collector->words.push_back({event->text_position, event->length, EventSample(*event, collector->rate_hz)});
    } else if (event->type == espeakEVENT_PHONEME) {
      // id.string is a char[8] that is NUL-terminated only when the name is shorter than 8.
      const char* name = event->id.string;
      const std::string phone(name, strnlen(name, sizeof(event->id.string)));
      if (phone.empty()) continue;
      const bool pause = phone.front() == '_';
      collector->phones.push_back({pause ? "_" : phone, EventSample(*event, collector->rate_hz),
                                   pause ? -1 : static_cast<int>(collector->words.size()) - 1});
    }
  }
  return 0;  // 0 = continue synthesis
}

void InitialiseLocked(Engine& engine) {
  if (engine.tried) return;
  engine.tried = true;
  // DONT_EXIT: without it espeak-ng calls exit(1) when its data is missing.
  const int rate = espeak_Initialize(AUDIO_OUTPUT_SYNCHRONOUS, 0, nullptr,
                                     espeakINITIALIZE_PHONEME_EVENTS | espeakINITIALIZE_DONT_EXIT);
  const char* data_path = nullptr;
  espeak_Info(&data_path);
  const std::string where = data_path ? data_path : "(unknown)";
  std::error_code error;
  if (rate <= 0) {
    engine.failure = "espeak-ng failed to initialise (data folder " + where +
                     "); install espeak-ng-data or set ESPEAK_DATA_PATH";
    return;
  }
  // espeak_Initialize can report success with its data missing; its phoneme table proves it is there.
  if (!data_path || !std::filesystem::exists(std::filesystem::path(data_path) / "phontab", error)) {
    engine.failure = "espeak-ng's data folder " + where +
                     " is missing or incomplete (no phontab); install espeak-ng-data or set ESPEAK_DATA_PATH";
    return;
  }
  espeak_SetSynthCallback(SynthCallback);
  engine.rate_hz = rate;
}

enum class SynthStatus : std::int32_t { kOk = 0, kNoVoice = 1, kSynthFailed = 2, kProcessFailed = 3 };

// A Collector flattened in native byte order for the pipe (parent and child are one binary).
class Wire {
 public:
  template <typename T>
  void Put(const T& value) {
    buffer_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void PutBytes(const void* data, std::size_t size) { buffer_.append(static_cast<const char*>(data), size); }
  const std::string& buffer() const { return buffer_; }

 private:
  std::string buffer_;
};

class WireReader {
 public:
  explicit WireReader(std::string_view data) : data_(data) {}
  template <typename T>
  bool Get(T& value) {
    return GetBytes(&value, sizeof(T));
  }
  bool GetBytes(void* out, std::size_t size) {
    if (data_.size() - at_ < size) return false;
    std::memcpy(out, data_.data() + at_, size);
    at_ += size;
    return true;
  }

 private:
  std::string_view data_;
  std::size_t at_ = 0;
};

void SetParameters(const SpeechOptions& options) {
  // Absolute values, set after the voice because loading a voice may reset them.
  espeak_SetParameter(espeakRATE, static_cast<int>(std::lround(options.words_per_minute)), 0);
  espeak_SetParameter(espeakPITCH, static_cast<int>(std::lround(options.pitch)), 0);
  espeak_SetParameter(espeakRANGE, static_cast<int>(std::lround(options.pitch_range)), 0);
  espeak_SetParameter(espeakWORDGAP, options.word_gap_10ms, 0);
  espeak_SetParameter(espeakPUNCTUATION, espeakPUNCT_NONE, 0);
  espeak_SetParameter(espeakCAPITALS, 0, 0);
}

// Runs in the forked child: synthesise, send the Collector through `fd`, exit without running
// the parent's atexit handlers or destructors.
[[noreturn]] void RunChild(int fd, const std::string& text, const SpeechOptions& options, int rate_hz) {
  int exit_code = 0;
  try {
    Collector collector;
    collector.rate_hz = rate_hz;
    active_collector = &collector;
    SynthStatus status = SynthStatus::kOk;
    if (espeak_SetVoiceByName(options.voice.c_str()) != EE_OK) {
      status = SynthStatus::kNoVoice;
    } else {
      SetParameters(options);
      if (espeak_Synth(text.c_str(), text.size() + 1, 0, POS_CHARACTER, 0, espeakCHARS_UTF8, nullptr, nullptr) !=
          EE_OK) {
        status = SynthStatus::kSynthFailed;
      }
    }
    Wire wire;
    wire.Put(status);
    wire.Put(static_cast<std::uint64_t>(collector.samples.size()));
    wire.PutBytes(collector.samples.data(), collector.samples.size() * sizeof(short));
    wire.Put(static_cast<std::uint64_t>(collector.phones.size()));
    for (const RawPhone& phone : collector.phones) {
      wire.Put(static_cast<std::uint8_t>(phone.phone.size()));
      wire.PutBytes(phone.phone.data(), phone.phone.size());
      wire.Put(static_cast<std::int64_t>(phone.start_sample));
      wire.Put(static_cast<std::int32_t>(phone.word_index));
    }
    wire.Put(static_cast<std::uint64_t>(collector.words.size()));
    for (const RawWord& word : collector.words) {
      wire.Put(static_cast<std::int32_t>(word.text_position));
      wire.Put(static_cast<std::int32_t>(word.length));
      wire.Put(static_cast<std::int64_t>(word.start_sample));
    }
    const std::string& data = wire.buffer();
    for (std::size_t done = 0; done < data.size();) {
      const ssize_t n = write(fd, data.data() + done, data.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        exit_code = 2;
        break;
      }
      done += static_cast<std::size_t>(n);
    }
  } catch (...) {
    exit_code = 3;
  }
  close(fd);
  _exit(exit_code);
}

bool Decode(std::string_view data, SynthStatus& status, Collector& collector) {
  WireReader in(data);
  std::uint64_t count = 0;
  if (!in.Get(status) || !in.Get(count) || count > data.size() / sizeof(short)) return false;
  collector.samples.resize(count);
  if (!in.GetBytes(collector.samples.data(), count * sizeof(short)) || !in.Get(count)) return false;
  for (std::uint64_t i = 0; i < count; ++i) {
    std::uint8_t length = 0;
    RawPhone phone;
    std::int64_t start = 0;
    std::int32_t word = 0;
    if (!in.Get(length)) return false;
    phone.phone.resize(length);
    if (!in.GetBytes(phone.phone.data(), length) || !in.Get(start) || !in.Get(word)) return false;
    phone.start_sample = static_cast<long>(start);
    phone.word_index = word;
    collector.phones.push_back(std::move(phone));
  }
  if (!in.Get(count)) return false;
  for (std::uint64_t i = 0; i < count; ++i) {
    std::int32_t position = 0, length = 0;
    std::int64_t start = 0;
    if (!in.Get(position) || !in.Get(length) || !in.Get(start)) return false;
    collector.words.push_back({position, length, static_cast<long>(start)});
  }
  return true;
}

// espeak-ng keeps synthesis state between utterances (the pitch-flutter phase in
// wavegen.c's AdvanceParameters is a function-static never reset, and clause state carries over),
// so the same text gives different samples and phone times depending on what was said before,
// and espeak_Terminate/espeak_Initialize do not reset it. Every utterance is therefore
// synthesised in a fork of this process, whose engine was initialised but never spoke: each one
// starts from the same pristine state and the parent's engine is never touched.
SynthStatus SynthesiseInChild(const std::string& text, const SpeechOptions& options, Collector& collector) {
  int fds[2];
  if (pipe(fds) != 0) throw Error(std::string("cannot start espeak-ng synthesis: pipe: ") + std::strerror(errno));
  const pid_t pid = fork();
  if (pid < 0) {
    const int error = errno;
    close(fds[0]);
    close(fds[1]);
    throw Error(std::string("cannot start espeak-ng synthesis: fork: ") + std::strerror(error));
  }
  if (pid == 0) {
    close(fds[0]);
    RunChild(fds[1], text, options, collector.rate_hz);
  }
  close(fds[1]);
  std::string data;
  char chunk[65536];
  for (;;) {
    const ssize_t n = read(fds[0], chunk, sizeof(chunk));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    data.append(chunk, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int wait_status = 0;
  while (waitpid(pid, &wait_status, 0) < 0 && errno == EINTR) {
  }
  SynthStatus status = SynthStatus::kProcessFailed;
  // A complete message is trusted even when waitpid cannot report (SIGCHLD ignored).
  if (!Decode(data, status, collector)) return SynthStatus::kProcessFailed;
  return status;
}

bool IsDental(std::string_view phone) {
  return phone == "t" || phone == "d" || phone == "n" || phone == "s" || phone == "l";
}
bool IsRetroflex(std::string_view phone) {
  return phone == "rt" || phone == "rd" || phone == "rn" || phone == "rs" || phone == "rl";
}

// Byte offset of every code point of `text` (plus one past the end), or nullopt for invalid UTF-8.
std::optional<std::vector<std::size_t>> CodePointOffsets(std::string_view text) {
  std::vector<std::size_t> offsets;
  std::size_t i = 0;
  while (i < text.size()) {
    const auto lead = static_cast<unsigned char>(text[i]);
    std::size_t length = 0;
    if (lead < 0x80) length = 1;
    else if ((lead >> 5) == 0x6 && lead >= 0xC2) length = 2;
    else if ((lead >> 4) == 0xE) length = 3;
    else if ((lead >> 3) == 0x1E && lead <= 0xF4) length = 4;
    else return std::nullopt;
    if (i + length > text.size()) return std::nullopt;
    for (std::size_t k = 1; k < length; ++k) {
      if ((static_cast<unsigned char>(text[i + k]) & 0xC0) != 0x80) return std::nullopt;
    }
    offsets.push_back(i);
    i += length;
  }
  offsets.push_back(text.size());
  return offsets;
}

struct Segment {
  std::string phone;
  long start = 0;  // samples
  long end = 0;
  int word_index = -1;
};

// Raw events → contiguous, gap-free segments over [0, total): a leading pause fills the silence
// before the first phone, zero-length phones vanish, adjacent pauses merge.
std::vector<Segment> BuildSegments(const std::vector<RawPhone>& raw, long total) {
  std::vector<Segment> segments;
  if (total <= 0) return segments;
  long previous = 0;
  std::vector<Segment> timed;
  for (const RawPhone& phone : raw) {
    const long start = std::clamp(phone.start_sample, previous, total);  // monotone, inside audio
    timed.push_back({phone.phone, start, total, phone.word_index});
    previous = start;
  }
  for (std::size_t i = 0; i + 1 < timed.size(); ++i) timed[i].end = timed[i + 1].start;
  if (timed.empty() || timed.front().start > 0) {
    timed.insert(timed.begin(), Segment{"_", 0, timed.empty() ? total : timed.front().start, -1});
  }
  for (Segment& segment : timed) {
    if (segment.end <= segment.start) continue;
    if (!segments.empty() && segment.phone == "_" && segments.back().phone == "_") {
      segments.back().end = segment.end;
      continue;
    }
    segments.push_back(std::move(segment));
  }
  return segments;
}

void MergeRetroflexes(std::vector<Segment>& segments, bool across_words) {
  for (Segment& segment : segments) {
    if (segment.phone == "s.") segment.phone = "rs";
  }
  // Rule 1: R + dental → one retroflex segment.
  std::vector<Segment> merged;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    Segment& current = segments[i];
    if (current.phone == "R" && i + 1 < segments.size() && IsDental(segments[i + 1].phone) &&
        current.word_index >= 0 && segments[i + 1].word_index >= 0) {
      const Segment& next = segments[i + 1];
      bool allowed = current.word_index == next.word_index;
      if (!allowed && across_words) {
        // The first word must keep a phone of its own, or its interval would vanish.
        allowed = !merged.empty() && merged.back().word_index == current.word_index;
      }
      if (allowed) {
        merged.push_back({"r" + next.phone, current.start, next.end, next.word_index});
        ++i;
        continue;
      }
    }
    merged.push_back(std::move(current));
  }
  // Rule 2: retroflexion spreads to following dentals of the same word.
  for (std::size_t i = 1; i < merged.size(); ++i) {
    if (IsDental(merged[i].phone) && IsRetroflex(merged[i - 1].phone) &&
        merged[i].word_index == merged[i - 1].word_index) {
      merged[i].phone = "r" + merged[i].phone;
    }
  }
  segments = std::move(merged);
}

}  // namespace

void SpeechOptions::Check() const {
  CheckOption(!voice.empty(), "SpeechOptions", "voice", "\"\"", "must name an espeak-ng voice");
  CheckOption(words_per_minute >= espeakRATE_MINIMUM && words_per_minute <= espeakRATE_MAXIMUM, "SpeechOptions",
              "words_per_minute", words_per_minute, "must be in [80, 450]");
  CheckOption(pitch >= 0 && pitch <= 100, "SpeechOptions", "pitch", pitch, "must be in [0, 100]");
  CheckOption(pitch_range >= 0 && pitch_range <= 100, "SpeechOptions", "pitch_range", pitch_range,
              "must be in [0, 100]");
  CheckOption(word_gap_10ms >= 0 && word_gap_10ms <= 1000, "SpeechOptions", "word_gap_10ms", word_gap_10ms,
              "must be in [0, 1000]");
}

EspeakFrontEnd::EspeakFrontEnd() {
  std::lock_guard lock(EngineMutex());
  Engine& engine = TheEngine();
  InitialiseLocked(engine);
  if (!engine.failure.empty()) throw Error(engine.failure);
  rate_hz_ = engine.rate_hz;
}

SpokenUtterance EspeakFrontEnd::Speak(std::string_view utf8_text, const SpeechOptions& options) {
  options.Check();
  const auto offsets = CodePointOffsets(utf8_text);
  if (!offsets) throw Error("text for espeak-ng is not valid UTF-8: \"" + std::string(utf8_text) + "\"");
  const std::string text(utf8_text);  // espeak needs a NUL-terminated copy

  Collector collector;
  {
    std::lock_guard lock(EngineMutex());
    collector.rate_hz = TheEngine().rate_hz;
    const SynthStatus status = SynthesiseInChild(text, options, collector);
    if (status == SynthStatus::kNoVoice) {
      throw Error("espeak-ng has no voice \"" + options.voice +
                  "\"; \"espeak-ng --voices\" lists the installed ones (facecap's prompts need \"sv\")");
    }
    if (status != SynthStatus::kOk) throw Error("espeak-ng failed to synthesise \"" + text + "\"");
  }

  SpokenUtterance utterance;
  utterance.text = text;
  utterance.rate_hz = collector.rate_hz;
  utterance.audio.reserve(collector.samples.size());
  for (const short sample : collector.samples) utterance.audio.push_back(static_cast<float>(sample) / 32768.0f);
  const long total = static_cast<long>(collector.samples.size());

  std::vector<Segment> segments = BuildSegments(collector.phones, total);
  MergeRetroflexes(segments, options.retroflex_across_words);

  const double rate = utterance.rate_hz;
  for (const Segment& segment : segments) {
    utterance.phones.push_back({segment.phone, segment.start / rate, segment.end / rate, segment.word_index});
  }

  const std::size_t character_count = offsets->size() - 1;
  for (std::size_t w = 0; w < collector.words.size(); ++w) {
    const RawWord& word = collector.words[w];
    // espeak counts characters from 1; clamp in case it points past the end (trailing pauses).
    const std::size_t first = std::min<std::size_t>(static_cast<std::size_t>(std::max(word.text_position - 1, 0)),
                                                    character_count);
    const std::size_t last = std::min<std::size_t>(first + static_cast<std::size_t>(std::max(word.length, 0)),
                                                   character_count);
    Interval interval;
    interval.label = text.substr((*offsets)[first], (*offsets)[last] - (*offsets)[first]);
    const double at = std::clamp(word.start_sample, 0L, total) / rate;
    interval.start_s = interval.end_s = at;
    bool seen = false;
    for (const SpokenPhone& phone : utterance.phones) {
      if (phone.word_index != static_cast<int>(w)) continue;
      if (!seen) interval.start_s = phone.start_s;
      interval.end_s = phone.end_s;
      seen = true;
    }
    utterance.words.push_back(std::move(interval));
  }
  return utterance;
}

}  // namespace facecap::core
