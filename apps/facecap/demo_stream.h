#pragma once
// The demo's acquisition step: the simulated session's takes of one emotion served by the emulated
// QTM tracker on a loopback port, recorded by a QTM RT client through the crash-safe recorder
// into a new session, as a lab would, and compared with what was served.
#include <filesystem>
#include <string>

namespace facecap::cli {

struct StreamResult {
  int takes = 0;
  long long frames = 0, dropped = 0;
  int mismatched_takes = 0;  // recorded markers that differ from the served ones (must be 0)
  double p99_latency_ms = 0.0;
};

// Streams at the tracker's real frame rate, so the demo passes `max_takes` (the first takes by
// id; 0 = all) to keep its length independent of the session size.
StreamResult StreamAndRecord(const std::filesystem::path& simulated_session, const std::filesystem::path& recorded_session,
                             const std::string& emotion, int max_takes = 0);

}  // namespace facecap::cli
