// libFuzzer target: the QTM RT packet reader, the Data-packet decoder, the event and discovery
// decoders and the parameter-XML parser must reject any input with facecap::Error, never crash,
// hang or allocate without bound. Decoded data packets must re-encode and decode to the same shape.
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>

#include "acquisition/qtm/parameters_xml.h"
#include "acquisition/qtm/protocol.h"
#include "core/error.h"
#include "core/log.h"

using namespace facecap::acq::qtm;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = (facecap::Log().set_level(spdlog::level::off), true);
  (void)quiet;
  const std::span<const std::uint8_t> bytes(data, size);
  try {
    DecodeDiscoverRequest(bytes);
  } catch (const facecap::Error&) {
  }
  try {
    DecodeDiscoverReply(bytes);
  } catch (const facecap::Error&) {
  }
  // The input as a byte stream, fed in uneven pieces as a socket would deliver it.
  PacketReader reader(1u << 20);
  std::size_t fed = 0, step = 1;
  try {
    while (fed < size) {
      const std::size_t n = std::min(step, size - fed);
      reader.Feed(data + fed, n);
      fed += n;
      step = step * 3 + 1;
      while (auto packet = reader.Next()) {
        try {
          switch (packet->type) {
            case PacketType::kData: {
              const facecap::acq::Frame frame = DecodeDataPacket(*packet);
              const ComponentType all[] = {ComponentType::k3dRes, ComponentType::k3dNoLabelsRes,
                                           ComponentType::kAnalog, ComponentType::kTimecode};
              const std::string again = EncodeDataPacket(frame, all);
              const facecap::acq::Frame back = DecodeDataPayload(AsBytes(std::string_view(again).substr(8)), 8);
              if (back.positions.size() != frame.positions.size() || back.unlabelled.size() != frame.unlabelled.size() ||
                  back.timecodes.size() != frame.timecodes.size())
                std::abort();
              break;
            }
            case PacketType::kXml: ParseParametersXml(packet->Text()); break;
            case PacketType::kEvent: DecodeEvent(*packet); break;
            default: break;
          }
        } catch (const facecap::Error&) {
        }
      }
    }
  } catch (const facecap::Error&) {
  }
  // The whole input as a Data payload and as XML too, so the corpus need not be framed.
  try {
    DecodeDataPayload(bytes, 0);
  } catch (const facecap::Error&) {
  }
  try {
    ParseParametersXml(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const facecap::Error&) {
  }
  return 0;
}
