// Reading a take journal (format in journal.h) so that damage costs only the bytes it hit: a
// record that fails its checksum is skipped and reading resynchronises on the next record whose
// checksum holds; a damaged header is rebuilt from its copy (the first record), else from its
// text as read, else from what the frames say; every skipped byte is reported.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include <fmt/format.h>

#include "acquisition/recorder/journal.h"
#include "acquisition/recorder/journal_records.h"
#include "core/error.h"
#include "core/io/file_util.h"

namespace facecap::acq {
namespace {

using Json = nlohmann::ordered_json;
using namespace journal_records;

constexpr std::size_t kNpos = std::string_view::npos;
// Ranges listed one by one in the summary; the rest are counted.
constexpr std::size_t kListedRanges = 5;

bool IsKnownType(std::uint32_t type) {
  return type == kTypeFrame || type == kTypeEvent || type == kTypeAudio || type == kTypeClosed || type == kTypeHeader;
}

// What the header holds.
struct HeaderFacts {
  StreamDescription description;
  Json metadata = Json::object();
  std::string created_utc;
  std::optional<JournalAudio> audio;
};

// The header's JSON. Throws FormatError at `offset` (the JSON's first byte).
HeaderFacts ParseHeaderJson(std::string_view text, const std::string& source, std::size_t offset) {
  HeaderFacts facts;
  try {
    const Json header = Json::parse(text);
    const Json& stream = header.at("stream");
    StreamDescription& d = facts.description;
    d.rate_hz = stream.at("rate_hz").get<double>();
    d.unlabelled = stream.value("unlabelled", false);
    d.marker_names = stream.at("marker_names").get<std::vector<std::string>>();
    for (const auto& a : stream.value("analog", Json::array()))
      d.analog.push_back({a.at("name").get<std::string>(), a.value("unit", ""), a.value("rate_hz", 0.0),
                          a.value("device_id", 0u)});
    facts.metadata = header.value("metadata", Json::object());
    facts.created_utc = header.value("created_utc", "");
    if (const auto audio = header.find("audio"); audio != header.end() && audio->is_object()) {
      JournalAudio a;
      a.format.rate_hz = audio->at("rate_hz").get<int>();
      a.format.channels = audio->at("channels").get<int>();
      a.format.channel_names = audio->value("channel_names", std::vector<std::string>{});
      a.source = audio->value("source", "");
      if (a.format.rate_hz <= 0 || a.format.channels <= 0 || a.format.channels > static_cast<int>(kMaxAudioChannels))
        throw FormatError::AtByte(source, offset, "an audio rate > 0 and 1..256 channels in the header");
      facts.audio = std::move(a);
    }
  } catch (const nlohmann::json::exception& e) {
    throw FormatError::AtByte(source, offset, std::string("a valid JSON header: ") + e.what());
  }
  return facts;
}

// The framing and checksum of the record at `pos` (its payload is not decoded); `reason` says why
// it does not hold.
struct RecordCheck {
  bool ok = false;
  std::uint32_t type = 0, length = 0;
  std::string reason;
};

RecordCheck CheckRecord(std::string_view bytes, std::size_t pos, const JournalReadOptions& options) {
  RecordCheck r;
  const std::size_t left = bytes.size() - pos;
  if (left < kRecordOverhead) {
    r.reason = fmt::format("torn record at byte {}: {} bytes left, a record needs at least {}", pos, left, kRecordOverhead);
    return r;
  }
  r.type = GetU32(bytes.data() + pos);
  r.length = GetU32(bytes.data() + pos + 4);
  if (r.length > options.max_record_bytes) {
    r.reason = fmt::format("corrupt record at byte {}: length {} exceeds the limit of {} bytes", pos, r.length,
                           options.max_record_bytes);
  } else if (r.length > left - kRecordOverhead) {
    r.reason = fmt::format("torn record at byte {}: length {} runs past the end of the file ({} bytes)", pos, r.length,
                           bytes.size());
  } else if (GetU32(bytes.data() + pos + 8 + r.length) != Crc32c(bytes.substr(pos, 8 + r.length))) {
    r.reason = fmt::format("checksum mismatch in record at byte {} (torn or corrupt)", pos);
  } else {
    r.ok = true;
  }
  return r;
}

// Scans forward from `from` for the next record of a known type whose checksum holds. Checksum
// work is charged to `budget` (bytes) so a file full of near-records stays linear: when it runs
// out the scan gives up (kNpos, `gave_up`).
std::size_t FindNextRecord(std::string_view bytes, std::size_t from, const JournalReadOptions& options,
                           std::uint64_t& budget, bool& gave_up) {
  for (std::size_t p = from; p + kRecordOverhead <= bytes.size(); ++p) {
    if (!IsKnownType(GetU32(bytes.data() + p))) continue;
    const std::uint32_t length = GetU32(bytes.data() + p + 4);
    if (length > options.max_record_bytes || length > bytes.size() - p - kRecordOverhead) continue;
    if (budget < length + 8u) {
      gave_up = true;
      return kNpos;
    }
    budget -= length + 8u;
    if (GetU32(bytes.data() + p + 8 + length) == Crc32c(bytes.substr(p, 8 + length))) return p;
  }
  return kNpos;
}

// Records in a damaged stretch whose framing can be followed from its start (at least 1).
std::uint64_t CountFramed(std::string_view bytes, std::size_t begin, std::size_t end) {
  std::uint64_t count = 0;
  for (std::size_t p = begin; p < end;) {
    ++count;
    if (end - p < kRecordOverhead || !IsKnownType(GetU32(bytes.data() + p))) break;
    const std::uint64_t length = GetU32(bytes.data() + p + 4);
    if (length > end - p - kRecordOverhead) break;
    p += kRecordOverhead + static_cast<std::size_t>(length);
  }
  return std::max<std::uint64_t>(count, 1);
}

// The frame rate the frames' own numbers and timestamps give (median over consecutive pairs),
// snapped to a whole number of Hz when within 0.1 %; nullopt without two usable frames or for a
// rate no tracker has.
std::optional<double> RateFromFrames(const std::vector<Frame>& frames) {
  std::vector<double> rates;
  for (std::size_t i = 1; i < frames.size() && rates.size() < 10000; ++i) {
    // In doubles: the values are whatever the bytes say, and must not overflow.
    const double frames_apart = static_cast<double>(frames[i].frame_number) - frames[i - 1].frame_number;
    const double us_apart = static_cast<double>(frames[i].timestamp_us) - static_cast<double>(frames[i - 1].timestamp_us);
    if (frames_apart > 0 && us_apart > 0) rates.push_back(frames_apart * 1e6 / us_apart);
  }
  if (rates.empty()) return std::nullopt;
  std::nth_element(rates.begin(), rates.begin() + static_cast<std::ptrdiff_t>(rates.size() / 2), rates.end());
  const double rate = rates[rates.size() / 2];
  if (!(rate >= 0.1 && rate <= 1e5)) return std::nullopt;  // no tracker runs outside this
  const double whole = std::round(rate);
  return whole > 0 && std::abs(rate - whole) <= 1e-3 * whole ? whole : rate;
}

// The audio format the blocks imply: their channel count, and a standard rate from their sample
// counters over the host clock. nullopt without two blocks a measurable time apart.
std::optional<JournalAudio> AudioFromBlocks(const std::vector<AudioBlock>& blocks) {
  for (std::size_t i = 1; i < blocks.size(); ++i) {
    const AudioBlock& a = blocks[i - 1];
    const AudioBlock& b = blocks[i];
    if (a.channels != b.channels || b.first_sample <= a.first_sample || b.host_ns <= a.host_ns) continue;
    const double rate = static_cast<double>(b.first_sample - a.first_sample) * 1e9 /
                        (static_cast<double>(b.host_ns) - static_cast<double>(a.host_ns));
    int best = 0;
    for (const int standard : {8000, 11025, 16000, 22050, 24000, 32000, 44100, 48000, 88200, 96000, 176400, 192000})
      if (best == 0 || std::abs(rate - standard) < std::abs(rate - best)) best = standard;
    if (std::abs(rate - best) > 0.05 * best) continue;
    JournalAudio audio;
    audio.format.rate_hz = best;
    audio.format.channels = a.channels;
    audio.source = "unknown (rebuilt from the audio records)";
    return audio;
  }
  return std::nullopt;
}

// An audio block read before the header's audio format is settled, with where it lies.
struct PendingAudio {
  std::size_t begin = 0, end = 0;
  AudioBlock block;
};

struct Walk {
  std::size_t first_record = kNpos;  // where the records begin
  std::optional<HeaderFacts> header_copy;
  std::size_t header_copy_at = 0;
  std::vector<PendingAudio> audio;
};

// Reads every record from `begin` into `out` (frames, events, closed; audio into walk.audio),
// skipping damaged stretches.
void WalkRecords(std::string_view bytes, std::size_t begin, const std::string& source,
                 const JournalReadOptions& options, JournalContents& out, Walk& walk) {
  std::uint64_t budget = 4 * static_cast<std::uint64_t>(bytes.size()) + (1u << 20);
  std::size_t pos = begin;
  out.valid_bytes = begin;
  while (pos < bytes.size()) {
    const RecordCheck check = CheckRecord(bytes, pos, options);
    if (!check.ok) {
      bool gave_up = false;
      const std::size_t next = FindNextRecord(bytes, pos + 1, options, budget, gave_up);
      if (next == kNpos) {  // nothing valid follows: a torn tail (or too much damage to search)
        out.stop_reason = gave_up ? check.reason + "; gave up searching the rest for intact records" : check.reason;
        break;
      }
      out.skipped.push_back({pos, next, CountFramed(bytes, pos, next), check.reason});
      pos = next;
      continue;
    }
    const std::size_t end = pos + kRecordOverhead + check.length;
    const std::string_view payload = bytes.substr(pos + 8, check.length);
    bool ok = true;
    if (check.type == kTypeFrame) {
      Frame frame;
      ok = DecodeFrame(payload, frame);
      if (ok) out.frames.push_back(std::move(frame));
    } else if (check.type == kTypeEvent) {
      SourceEvent event;
      ok = DecodeEvent(payload, event);
      if (ok) out.events.push_back(std::move(event));
    } else if (check.type == kTypeAudio) {
      PendingAudio pending{pos, end, {}};
      ok = DecodeAudio(payload, pending.block);
      if (ok) walk.audio.push_back(std::move(pending));
    } else if (check.type == kTypeClosed) {
      ok = check.length == 16;
      if (ok) out.closed = true;
    } else if (check.type == kTypeHeader && !walk.header_copy) {
      try {
        walk.header_copy = ParseHeaderJson(payload, source, pos + 8);
        walk.header_copy_at = pos;
      } catch (const FormatError&) {  // a copy that does not parse is no copy
      }
    }  // other types: written by a later version; skipped, their checksum vouches for the framing
    if (walk.first_record == kNpos) walk.first_record = pos;
    if (!ok) out.skipped.push_back({pos, end, 1, fmt::format("corrupt record at byte {}: payload does not parse", pos)});
    pos = end;
    out.valid_bytes = pos;
    if (out.closed && pos < bytes.size()) {
      out.stop_reason = fmt::format("{} bytes after the closed record at byte {} ignored", bytes.size() - pos, pos);
      break;
    }
  }
}

// A damaged header: its copy, else its own text as read (checked against the frames), else what
// the frames say. Sets out.header_repair; throws FormatError when nothing tells the stream.
HeaderFacts RepairHeader(std::string_view bytes, const std::string& source, const std::string& damage,
                         const Walk& walk, JournalContents& out) {
  const std::optional<double> frame_rate = RateFromFrames(out.frames);
  // Whatever the header is rebuilt from, its rate must be usable: the frames' own when it is not.
  const auto usable_rate = [&](HeaderFacts& facts, std::vector<std::string>& notes) {
    double& rate = facts.description.rate_hz;
    if (std::isfinite(rate) && rate > 0) return;
    if (!frame_rate)
      throw FormatError::AtByte(source, 0, fmt::format("a usable stream rate (the header is damaged: {}; its rebuilt "
                                                       "rate_hz is {} and no two frames tell the frame rate)",
                                                       damage, rate));
    notes.push_back(fmt::format("rate_hz {} replaced by the frames' {} Hz", rate, *frame_rate));
    rate = *frame_rate;
  };
  if (walk.header_copy) {
    HeaderFacts facts = *walk.header_copy;
    std::vector<std::string> notes;
    usable_rate(facts, notes);
    out.header_repair = fmt::format("header damaged ({}); rebuilt from its copy at byte {}{}", damage,
                                    walk.header_copy_at, notes.empty() ? "" : ", " + notes.front());
    return facts;
  }
  const std::size_t markers = out.frames.empty() ? 0 : out.frames.front().positions.size() / 3;
  std::vector<std::string> notes;
  std::optional<HeaderFacts> facts;
  // Older journals have no copy: the text may still parse (a flipped bit inside a string or a
  // number), between the JSON length or, when that is what was hit, the first intact record.
  const std::size_t records = walk.first_record == kNpos ? bytes.size() : walk.first_record;
  std::vector<std::size_t> ends;
  if (bytes.size() >= kHeaderFixed + 4) {
    const std::uint64_t by_length = kHeaderFixed + static_cast<std::uint64_t>(GetU32(bytes.data() + 12));
    if (by_length + 4 <= records) ends.push_back(static_cast<std::size_t>(by_length));
  }
  if (records >= kHeaderFixed + 4) ends.push_back(records - 4);
  for (const std::size_t end : ends) {
    try {
      facts = ParseHeaderJson(bytes.substr(kHeaderFixed, end - kHeaderFixed), source, kHeaderFixed);
      notes.push_back("its text was used as read");
      break;
    } catch (const FormatError&) {
    }
  }
  if (!facts) {
    if (!frame_rate)
      throw FormatError::AtByte(source, 0,
                                fmt::format("a journal header that is intact or has a copy (the header is damaged: "
                                            "{}; and no two frames tell the frame rate)",
                                            damage));
    facts.emplace();
    facts->description.rate_hz = *frame_rate;
    for (std::size_t m = 0; m < markers; ++m) facts->description.marker_names.push_back(fmt::format("M{:03}", m + 1));
    facts->description.unlabelled = markers == 0;
    notes.push_back(fmt::format("stream rebuilt from the frames: {} Hz, {} markers named M001…", *frame_rate, markers));
    if (std::any_of(out.frames.begin(), out.frames.end(), [](const Frame& f) { return !f.analog.empty(); }))
      notes.push_back("analog channels left out (their description was in the header)");
  } else {
    // The text's values are only as good as the frames confirm.
    StreamDescription& d = facts->description;
    if (frame_rate && !(std::abs(d.rate_hz - *frame_rate) <= 0.01 * *frame_rate)) {
      notes.push_back(fmt::format("rate_hz {} replaced by the frames' {} Hz", d.rate_hz, *frame_rate));
      d.rate_hz = *frame_rate;
    }
    if (!out.frames.empty() && !d.unlabelled && d.marker_names.size() != markers) {
      notes.push_back(fmt::format("{} marker names replaced by {} named M001… (the frames' count)", d.marker_names.size(), markers));
      d.marker_names.clear();
      for (std::size_t m = 0; m < markers; ++m) d.marker_names.push_back(fmt::format("M{:03}", m + 1));
    }
  }
  usable_rate(*facts, notes);
  if (!facts->audio && !walk.audio.empty()) {
    std::vector<AudioBlock> blocks;
    for (const auto& pending : walk.audio) blocks.push_back(pending.block);
    facts->audio = AudioFromBlocks(blocks);
    if (facts->audio)
      notes.push_back(fmt::format("audio format rebuilt from the audio records: {} Hz, {} channels",
                                  facts->audio->format.rate_hz, facts->audio->format.channels));
  }
  std::string joined;
  for (const auto& note : notes) joined += (joined.empty() ? "" : ", ") + note;
  out.header_repair = fmt::format("header damaged ({}) and without a copy; {}", damage, joined);
  return *facts;
}

// Why the header at the start of `bytes` cannot be trusted; empty when it is intact. Throws
// FormatError for an intact header of another version (a later facecap wrote it).
std::string HeaderDamage(std::string_view bytes, const std::string& source, std::size_t& header_end) {
  if (bytes.size() < kHeaderFixed + 4) return fmt::format("the file is only {} bytes", bytes.size());
  const bool magic = std::memcmp(bytes.data(), kMagic, sizeof kMagic) == 0;
  const std::uint32_t json_length = GetU32(bytes.data() + 12);
  if (json_length > bytes.size() - kHeaderFixed - 4)
    return fmt::format("a header length of {} at byte 12 that does not fit the file", json_length);
  header_end = kHeaderFixed + json_length;
  if (GetU32(bytes.data() + header_end) != Crc32c(bytes.substr(0, header_end)))
    return fmt::format("checksum mismatch at byte {}", header_end);
  if (!magic) return "its checksum holds but the magic is not \"FCJRNL\\r\\n\"";
  if (const std::uint32_t version = GetU32(bytes.data() + 8); version != kVersion)
    throw FormatError::AtByte(source, 8, fmt::format("journal version {} (this facecap reads {})", version, kVersion));
  return {};
}

std::string Summary(const JournalContents& out) {
  std::vector<std::string> parts;
  if (!out.header_repair.empty()) parts.push_back(out.header_repair);
  if (!out.skipped.empty()) {
    std::string ranges;
    for (std::size_t i = 0; i < out.skipped.size() && i < kListedRanges; ++i) {
      const JournalSkip& s = out.skipped[i];
      ranges += fmt::format("{}bytes {}..{} ({})", i ? "; " : "", s.begin, s.end, s.reason);
    }
    if (out.skipped.size() > kListedRanges) ranges += fmt::format("; and {} more", out.skipped.size() - kListedRanges);
    parts.push_back(fmt::format("skipped {} damaged stretch(es), {} bytes, at least {} record(s), kept every intact "
                                "record around them: {}",
                                out.skipped.size(), out.skipped_bytes(), out.skipped_records(), ranges));
  }
  if (!out.stop_reason.empty()) parts.push_back(out.stop_reason);
  std::string joined;
  for (const auto& part : parts) joined += (joined.empty() ? "" : "; ") + part;
  return joined;
}

}  // namespace

std::uint64_t JournalContents::skipped_bytes() const {
  std::uint64_t bytes = 0;
  for (const auto& s : skipped) bytes += s.end - s.begin;
  return bytes;
}

std::uint64_t JournalContents::skipped_records() const {
  std::uint64_t records = 0;
  for (const auto& s : skipped) records += s.records;
  return records;
}

nlohmann::json JournalContents::DamageDetails() const {
  nlohmann::json details = nlohmann::json::object();
  if (!skipped.empty()) {
    details["skipped_bytes"] = skipped_bytes();
    details["skipped_records"] = skipped_records();
    nlohmann::json ranges = nlohmann::json::array();
    for (const auto& s : skipped) ranges.push_back({{"begin", s.begin}, {"end", s.end}, {"reason", s.reason}});
    details["skipped_ranges"] = std::move(ranges);
  }
  if (!header_repair.empty()) details["header_repair"] = header_repair;
  return details;
}

JournalContents ParseJournal(std::string_view bytes, const std::string& source_name, const JournalReadOptions& options) {
  JournalContents out;
  out.file_bytes = bytes.size();
  std::size_t header_end = 0;
  const std::string damage = HeaderDamage(bytes, source_name, header_end);
  Walk walk;
  HeaderFacts header;
  if (damage.empty()) {
    header = ParseHeaderJson(bytes.substr(kHeaderFixed, header_end - kHeaderFixed), source_name, kHeaderFixed);
    WalkRecords(bytes, header_end + 4, source_name, options, out, walk);
  } else {
    // Where the header ends cannot be trusted: the records begin at the first one that verifies.
    std::uint64_t budget = 4 * static_cast<std::uint64_t>(bytes.size()) + (1u << 20);
    bool gave_up = false;
    const std::size_t first = FindNextRecord(bytes, std::min(bytes.size(), kHeaderFixed), options, budget, gave_up);
    if (first == kNpos) {
      if (bytes.size() < sizeof kMagic || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
        throw FormatError::AtByte(source_name, 0, "a facecap journal header (magic \"FCJRNL\\r\\n\")");
      throw FormatError::AtByte(source_name, header_end,
                                fmt::format("a valid header (the header is damaged: {}; and no intact record follows)",
                                            damage));
    }
    WalkRecords(bytes, first, source_name, options, out, walk);
    header = RepairHeader(bytes, source_name, damage, walk, out);
  }
  out.description = std::move(header.description);
  out.metadata = std::move(header.metadata);
  out.created_utc = std::move(header.created_utc);
  out.audio = std::move(header.audio);
  // Audio blocks must match the header's channel count; audio without an audio header is corrupt.
  for (auto& pending : walk.audio) {
    if (out.audio && pending.block.channels == out.audio->format.channels) {
      out.audio_blocks.push_back(std::move(pending.block));
      continue;
    }
    out.skipped.push_back({pending.begin, pending.end, 1,
                           fmt::format("corrupt record at byte {}: payload does not parse as the header's audio ({} "
                                       "channels, header: {})",
                                       pending.begin, pending.block.channels,
                                       out.audio ? std::to_string(out.audio->format.channels) : "no audio")});
  }
  std::sort(out.skipped.begin(), out.skipped.end(),
            [](const JournalSkip& a, const JournalSkip& b) { return a.begin < b.begin; });
  out.stop_reason = Summary(out);
  return out;
}

JournalContents ReadJournal(const std::filesystem::path& path, const JournalReadOptions& options) {
  return ParseJournal(io::ReadFileBytes(path), path.string(), options);
}

}  // namespace facecap::acq
