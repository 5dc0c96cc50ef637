// libFuzzer target: the USB framing parser and payload decoders. The first byte picks how the
// rest is split into Feed() calls, so arbitrary transfer boundaries are explored too. Every
// record that decodes must encode again and decode to the same values.
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "acquisition/usb/usb_framing.h"
#include "core/error.h"

namespace {

using namespace facecap::acq::usb;

bool SameFloats(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::bit_cast<std::uint32_t>(a[i]) != std::bit_cast<std::uint32_t>(b[i])) return false;
  return true;
}

// Parses exactly one record out of `bytes` (which must hold one whole record) and returns it.
RawRecord Reparse(const std::vector<std::uint8_t>& bytes) {
  FrameParser parser;
  parser.Feed(bytes);
  auto record = parser.Next();
  if (!record || parser.Next() || parser.stats().crc_errors || parser.stats().skipped_bytes) std::abort();
  return *record;
}

void Check(const RawRecord& record) {
  switch (record.type) {
    case RecordType::kDescription: {
      const auto decoded = DecodeDescription(record.payload);
      if (!decoded) return;
      const auto again = DecodeDescription(Reparse(EncodeDescription(*decoded)).payload);
      if (!again || !(*again == *decoded)) std::abort();
      return;
    }
    case RecordType::kFrame: {
      const auto decoded = DecodeFrame(record.payload);
      if (!decoded) return;
      const auto again = DecodeFrame(Reparse(EncodeFrame(*decoded)).payload);
      if (!again || again->frame_number != decoded->frame_number || again->timestamp_us != decoded->timestamp_us ||
          again->analog_first_sample != decoded->analog_first_sample ||
          again->samples_per_channel != decoded->samples_per_channel || !SameFloats(again->positions, decoded->positions) ||
          !SameFloats(again->analog, decoded->analog))
        std::abort();
      return;
    }
    case RecordType::kEvent: {
      const auto decoded = DecodeEvent(record.payload);
      if (!decoded) return;
      const auto again = DecodeEvent(Reparse(EncodeEvent(*decoded)).payload);
      if (!again || again->text != decoded->text || again->timestamp_us != decoded->timestamp_us) std::abort();
      return;
    }
    case RecordType::kCommand:
      if (const auto command = DecodeCommand(record.payload)) Reparse(EncodeCommand(*command));
      return;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 97;
  const std::span<const std::uint8_t> stream(data + 1, size - 1);
  FrameParser parser;
  std::size_t records = 0;
  for (std::size_t at = 0; at < stream.size(); at += chunk) {
    parser.Feed(stream.subspan(at, std::min(chunk, stream.size() - at)));
    while (auto record = parser.Next()) {
      ++records;
      try {
        Check(*record);
      } catch (const facecap::Error&) {
        std::abort();  // anything that decoded must be encodable
      }
    }
    // The parser must never hold more than one partial record plus the last piece.
    if (parser.buffered_bytes() > kMaxRecordBytes + chunk) std::abort();
  }
  // The parser's own count agrees with what it handed out.
  if (parser.stats().records != records) std::abort();
  return 0;
}
