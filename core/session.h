#pragma once
// What a recording session is, independent of its takes: who was recorded, with which tracker,
// marker layout and audio setup. Stored as `session.json` in a session folder; the acquisition
// catalog indexes sessions and takes, this is the part a user edits or a simulator writes.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/mpeg4/fapu.h"

namespace facecap::core {

struct SessionInfo {
  std::string name;          // e.g. "actor01-2026-12-12"
  std::string date;          // ISO 8601 date of the recording day
  std::string actor;         // actor id or name
  std::string language = "sv";
  std::string tracker;       // e.g. "Qualisys QTM 2023.1", "facecap simulator"
  double marker_rate_hz = 60.0;
  std::string marker_layout;  // path (relative to the session folder) or built-in layout name
  std::optional<Fapu> fapu;   // measured on the actor's neutral face, when known
  double audio_rate_hz = 48000.0;
  int speech_channel = 0;     // audio channel with the actor's speech
  int sync_channel = 1;       // audio channel with the tracker's sync signal; -1 when none
  std::vector<std::string> emotions;
  std::string prompts;        // prompt list file
  std::string notes;
  std::map<std::string, std::string> extra;  // anything else, kept through load/save

  // Throws OptionsError naming the bad field (rates > 0, channels >= 0 and distinct, …).
  void Check() const;

  // Throws FormatError naming the file and the bad field, IoError when unreadable.
  static SessionInfo Load(const std::filesystem::path& path);
  static SessionInfo FromJsonText(const std::string& text, const std::string& source_name);
  std::string ToJsonText() const;
  void Save(const std::filesystem::path& path) const;  // atomic
};

}  // namespace facecap::core
