#include "acquisition/recorder/journal_records.h"

namespace facecap::acq::journal_records {

void EncodeFrame(const Frame& frame, std::string& out) {
  PutU32(out, frame.frame_number);
  PutU64(out, static_cast<std::uint64_t>(frame.timestamp_us));
  PutU64(out, static_cast<std::uint64_t>(frame.received_ns));
  PutFloats(out, frame.positions);
  PutFloats(out, frame.residuals);
  PutCount(out, frame.unlabelled.size());
  for (const auto& p : frame.unlabelled) {
    PutF32(out, p.x);
    PutF32(out, p.y);
    PutF32(out, p.z);
    PutF32(out, p.residual);
    PutU32(out, p.id);
  }
  PutCount(out, frame.analog.size());
  for (const auto& block : frame.analog) {
    PutU32(out, block.device_id);
    PutU32(out, block.first_sample);
    PutU32(out, block.channel_count);
    PutU32(out, block.samples_per_channel);
    PutFloats(out, block.samples);
  }
  PutCount(out, frame.timecodes.size());
  for (const auto& tc : frame.timecodes) {
    PutU32(out, static_cast<std::uint32_t>(tc.kind));
    PutU32(out, tc.hi);
    PutU32(out, tc.lo);
  }
}

bool DecodeFrame(std::string_view payload, Frame& frame) {
  Cursor in(payload);
  std::uint32_t n = 0;
  if (!in.U32(frame.frame_number) || !in.I64(frame.timestamp_us) || !in.I64(frame.received_ns)) return false;
  if (!in.Floats(frame.positions) || !in.Floats(frame.residuals)) return false;
  if (!in.Count(n, 20)) return false;
  frame.unlabelled.resize(n);
  for (auto& p : frame.unlabelled)
    if (!in.F32(p.x) || !in.F32(p.y) || !in.F32(p.z) || !in.F32(p.residual) || !in.U32(p.id)) return false;
  if (!in.Count(n, 20)) return false;
  frame.analog.resize(n);
  for (auto& block : frame.analog)
    if (!in.U32(block.device_id) || !in.U32(block.first_sample) || !in.U32(block.channel_count) ||
        !in.U32(block.samples_per_channel) || !in.Floats(block.samples))
      return false;
  if (!in.Count(n, 12)) return false;
  frame.timecodes.resize(n);
  for (auto& tc : frame.timecodes) {
    std::uint32_t kind = 0;
    if (!in.U32(kind) || !in.U32(tc.hi) || !in.U32(tc.lo)) return false;
    tc.kind = static_cast<Timecode::Kind>(kind);
  }
  return in.remaining() == 0;
}

void EncodeEvent(const SourceEvent& event, std::string& out) {
  PutU32(out, static_cast<std::uint32_t>(event.kind));
  PutU64(out, static_cast<std::uint64_t>(event.received_ns));
  PutCount(out, event.text.size());
  out += event.text;
}

bool DecodeEvent(std::string_view payload, SourceEvent& event) {
  Cursor in(payload);
  std::uint32_t kind = 0, n = 0;
  if (!in.U32(kind) || kind > static_cast<std::uint32_t>(SourceEvent::Kind::kOther)) return false;
  event.kind = static_cast<SourceEvent::Kind>(kind);
  return in.I64(event.received_ns) && in.Count(n, 1) && in.Bytes(event.text, n) && in.remaining() == 0;
}

void EncodeAudio(const AudioBlock& block, std::string& out) {
  FACECAP_CHECK(block.channels > 0 && static_cast<std::uint32_t>(block.channels) <= kMaxAudioChannels);
  PutU64(out, block.first_sample);
  PutU64(out, static_cast<std::uint64_t>(block.host_ns));
  PutU32(out, static_cast<std::uint32_t>(block.channels));
  PutCount(out, static_cast<std::size_t>(block.frames()));
  // Whole frames only: a trailing partial frame cannot be placed.
  const std::size_t floats = static_cast<std::size_t>(block.frames()) * static_cast<std::size_t>(block.channels);
  for (std::size_t i = 0; i < floats; ++i) PutF32(out, block.samples[i]);
}

bool DecodeAudio(std::string_view payload, AudioBlock& block) {
  Cursor in(payload);
  std::uint32_t channels = 0, frames = 0;
  if (!in.U64(block.first_sample) || !in.I64(block.host_ns) || !in.U32(channels)) return false;
  if (channels == 0 || channels > kMaxAudioChannels || !in.Count(frames, 4u * channels)) return false;
  block.channels = static_cast<int>(channels);
  block.samples.resize(static_cast<std::size_t>(frames) * channels);
  for (float& v : block.samples) in.F32(v);
  return in.remaining() == 0;
}

}  // namespace facecap::acq::journal_records
