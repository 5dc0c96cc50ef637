#include "core/session.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/json_text.h"
#include "core/io/file_util.h"
#include "core/options.h"

namespace facecap::core {

void SessionInfo::Check() const {
  CheckOption(std::isfinite(marker_rate_hz) && marker_rate_hz > 0, "session", "marker_rate_hz",
              marker_rate_hz, "must be > 0");
  CheckOption(std::isfinite(audio_rate_hz) && audio_rate_hz > 0, "session", "audio_rate_hz",
              audio_rate_hz, "must be > 0");
  CheckOption(speech_channel >= 0, "session", "speech_channel", speech_channel, "must be >= 0");
  CheckOption(sync_channel >= -1, "session", "sync_channel", sync_channel,
              "must be >= 0, or -1 for no sync channel");
  CheckOption(sync_channel != speech_channel, "session", "sync_channel", sync_channel,
              "must differ from speech_channel");
}

namespace {

// Keys this struct owns; everything else in the file lands in `extra`.
constexpr const char* kKnownKeys[] = {"name", "date", "actor", "language", "tracker", "marker_rate_hz",
                                      "marker_layout", "audio_rate_hz", "speech_channel", "sync_channel",
                                      "emotions", "prompts", "notes", "format", "version", "fapu"};

bool IsKnownKey(const std::string& key) {
  for (const char* known : kKnownKeys)
    if (key == known) return true;
  return false;
}

}  // namespace

SessionInfo SessionInfo::FromJsonText(const std::string& text, const std::string& source_name) {
  const nlohmann::json json = io::ParseJson(text, source_name);
  if (!json.is_object()) throw FormatError(source_name, {}, "a JSON object describing a session");
  SessionInfo info;
  try {
    info.name = json.value("name", "");
    info.date = json.value("date", "");
    info.actor = json.value("actor", "");
    info.language = json.value("language", info.language);
    info.tracker = json.value("tracker", "");
    info.marker_rate_hz = json.value("marker_rate_hz", info.marker_rate_hz);
    info.marker_layout = json.value("marker_layout", "");
    info.audio_rate_hz = json.value("audio_rate_hz", info.audio_rate_hz);
    info.speech_channel = json.value("speech_channel", info.speech_channel);
    info.sync_channel = json.value("sync_channel", info.sync_channel);
    info.emotions = json.value("emotions", std::vector<std::string>{});
    info.prompts = json.value("prompts", "");
    info.notes = json.value("notes", "");
    if (json.contains("fapu")) {
      const auto& f = json.at("fapu");
      info.fapu = Fapu{f.at("irisd0_mm").get<double>(), f.at("es0_mm").get<double>(), f.at("ens0_mm").get<double>(),
                       f.at("mns0_mm").get<double>(), f.at("mw0_mm").get<double>()};
    }
    for (const auto& [key, value] : json.items())
      if (!IsKnownKey(key)) info.extra[key] = value.is_string() ? value.get<std::string>() : value.dump();
  } catch (const nlohmann::json::exception& error) {
    throw FormatError(source_name, {}, std::string("session fields of the right type: ") + error.what());
  }
  try {
    info.Check();
    if (info.fapu) info.fapu->Check();
  } catch (const OptionsError& error) {
    throw FormatError(source_name, {}, std::string("a valid session: ") + error.what());
  }
  return info;
}

SessionInfo SessionInfo::Load(const std::filesystem::path& path) {
  return FromJsonText(io::ReadFileBytes(path), path.string());
}

std::string SessionInfo::ToJsonText() const {
  nlohmann::ordered_json json;
  json["format"] = "facecap-session";
  json["version"] = 1;
  json["name"] = name;
  json["date"] = date;
  json["actor"] = actor;
  json["language"] = language;
  json["tracker"] = tracker;
  json["marker_rate_hz"] = marker_rate_hz;
  json["marker_layout"] = marker_layout;
  json["audio_rate_hz"] = audio_rate_hz;
  json["speech_channel"] = speech_channel;
  json["sync_channel"] = sync_channel;
  if (fapu)
    json["fapu"] = {{"irisd0_mm", fapu->irisd0}, {"es0_mm", fapu->es0}, {"ens0_mm", fapu->ens0},
                    {"mns0_mm", fapu->mns0}, {"mw0_mm", fapu->mw0}};
  json["emotions"] = emotions;
  json["prompts"] = prompts;
  json["notes"] = notes;
  for (const auto& [key, value] : extra) json[key] = value;
  return json.dump(2) + "\n";
}

void SessionInfo::Save(const std::filesystem::path& path) const {
  Check();
  io::WriteFileAtomically(path, ToJsonText());
}

}  // namespace facecap::core
