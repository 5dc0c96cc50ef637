#include "core/io/registry.h"

#include <algorithm>

#include "core/error.h"
#include "core/io/audio_file.h"
#include "core/io/bas_partitur.h"
#include "core/io/c3d.h"
#include "core/io/fap_file.h"
#include "core/io/file_util.h"
#include "core/io/htk_label.h"
#include "core/io/label_json.h"
#include "core/io/motive_csv.h"
#include "core/io/qtm_tsv.h"
#include "core/io/textgrid.h"
#include "core/io/trc.h"

namespace facecap::io {
namespace {

constexpr std::size_t kSniffBytes = 4096;

std::string LowerExtension(const std::filesystem::path& path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension;
}

std::string ExtensionList(std::optional<DataKind> kind) {
  std::string list;
  for (const auto& format : Formats()) {
    if (kind && format.kind != *kind) continue;
    for (auto extension : format.extensions) {
      if (!list.empty()) list += " ";
      list += extension;
    }
  }
  return list;
}

const FormatInfo& Expect(const std::filesystem::path& path, DataKind kind) {
  const FormatInfo& format = DetectFormat(path);
  if (format.kind != kind)
    throw Error(path.string() + " holds " + ToString(format.kind) + " (" + std::string(format.id) +
                "), not " + ToString(kind));
  return format;
}

}  // namespace

const char* ToString(DataKind kind) {
  switch (kind) {
    case DataKind::kMarkers: return "markers";
    case DataKind::kLabels: return "labels";
    case DataKind::kAudio: return "audio";
    case DataKind::kFap: return "faps";
  }
  return "?";
}

const std::vector<FormatInfo>& Formats() {
  // Order matters for sniffing: unambiguous magic first, the loosest text form (HTK) last.
  static const std::vector<FormatInfo> formats = {
      {"c3d", "C3D biomechanics file (Intel, DEC, MIPS; int16 or float)", DataKind::kMarkers, {".c3d"}, SniffC3d},
      {"audio", "WAV or FLAC audio (libsndfile)", DataKind::kAudio, {".wav", ".flac"}, SniffAudio},
      {"textgrid", "Praat TextGrid (long, short, chronological; UTF-8/UTF-16)", DataKind::kLabels, {".textgrid"}, SniffTextGrid},
      {"qtm-tsv", "Qualisys QTM 3D TSV export (+ _a.tsv analog)", DataKind::kMarkers, {".tsv"}, SniffQtmTsv},
      {"trc", "Motion Analysis TRC trajectories", DataKind::kMarkers, {".trc"}, SniffTrc},
      {"motive-csv", "OptiTrack Motive CSV export (markers; read only)", DataKind::kMarkers, {".csv"}, SniffMotiveCsv},
      {"label-json", "MFA / praatio JSON alignment", DataKind::kLabels, {".json"}, SniffLabelJson},
      {"bas-partitur", "BAS Partitur (WebMAUS MAU tier)", DataKind::kLabels, {".par"}, SniffBasPartitur},
      {"fap", "MPEG-4 ASCII facial animation parameters", DataKind::kFap, {".fap"}, SniffFap},
      {"htk", "HTK label file (100 ns units)", DataKind::kLabels, {".lab", ".htk", ".rec", ".mlf"}, SniffHtkLabel},
  };
  return formats;
}

const FormatInfo& DetectFormat(const std::filesystem::path& path) {
  const std::string head_bytes = ReadFileHead(path, kSniffBytes);
  const std::span<const std::uint8_t> head(reinterpret_cast<const std::uint8_t*>(head_bytes.data()),
                                           head_bytes.size());
  for (const auto& format : Formats())
    if (format.sniff(head)) return format;
  const std::string extension = LowerExtension(path);
  for (const auto& format : Formats())
    for (auto known : format.extensions)
      if (extension == known) return format;
  throw FormatError::AtByte(path.string(), 0,
                            "a known format (content not recognised; known extensions: " +
                                ExtensionList(std::nullopt) + ")");
}

const FormatInfo& FormatForWriting(const std::filesystem::path& path, DataKind kind) {
  const std::string extension = LowerExtension(path);
  for (const auto& format : Formats())
    if (format.kind == kind)
      for (auto known : format.extensions)
        if (extension == known) return format;
  throw Error("cannot write " + std::string(ToString(kind)) + " to " + path.string() +
              ": unknown extension \"" + extension + "\"; use one of " + ExtensionList(kind));
}

core::Take ReadTake(const std::filesystem::path& path) {
  const FormatInfo& format = Expect(path, DataKind::kMarkers);
  if (format.id == "c3d") return ReadC3d(path);
  if (format.id == "qtm-tsv") return ReadQtmTsv(path);
  if (format.id == "motive-csv") return ReadMotiveCsv(path);
  return ReadTrc(path);
}

void WriteTake(const core::Take& take, const std::filesystem::path& path) {
  const FormatInfo& format = FormatForWriting(path, DataKind::kMarkers);
  if (format.id == "c3d") return WriteC3d(take, path);
  if (format.id == "qtm-tsv") return WriteQtmTsv(take, path);
  if (format.id == "motive-csv")
    throw Error("cannot write markers to " + path.string() + ": Motive CSV is read only; use .c3d, .tsv or .trc");
  WriteTrc(take, path);
}

core::Annotation ReadAnnotation(const std::filesystem::path& path) {
  const FormatInfo& format = Expect(path, DataKind::kLabels);
  if (format.id == "textgrid") return ReadTextGrid(path);
  if (format.id == "label-json") return ReadLabelJson(path);
  if (format.id == "bas-partitur") return ReadBasPartitur(path);
  return ReadHtkLabel(path);
}

void WriteAnnotation(const core::Annotation& annotation, const std::filesystem::path& path) {
  const FormatInfo& format = FormatForWriting(path, DataKind::kLabels);
  if (format.id == "textgrid") return WriteTextGrid(annotation, path);
  if (format.id == "label-json") return WriteLabelJson(annotation, path);
  if (format.id == "bas-partitur") return WriteBasPartitur(annotation, path);
  WriteHtkLabel(annotation, path);
}

}  // namespace facecap::io
