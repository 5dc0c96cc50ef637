#include "prep/corpus_export.h"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string_view>
#include <utility>

#include "core/error.h"
#include "core/fap_sequence.h"
#include "core/io/fap_file.h"
#include "core/io/file_util.h"
#include "core/mpeg4/fap_table.h"
#include "core/options.h"
#include "prep/hdf5_util.h"

namespace facecap::prep {
namespace {

namespace fs = std::filesystem;
using namespace h5;  // NOLINT: the HDF5 helpers are this file's vocabulary

constexpr int kFormatVersion = 1;

// ---------------------------------------------------------------------------------------------
// Take metadata and readiness

struct TakeMeta {
  std::string emotion;
  std::string sentence_id;
  std::string text;
};

TakeMeta Meta(const PrepTake& take) {
  TakeMeta meta{take.info.emotion, take.info.sentence_id, take.info.text};
  // Take ids are "<sentence>-<emotion>-<n>" (docs/session-layout.md); a take.json written by
  // hand may lack the keys.
  const auto first = take.id.find('-');
  const auto last = take.id.rfind('-');
  if (meta.sentence_id.empty() && first != std::string::npos) meta.sentence_id = take.id.substr(0, first);
  if (meta.emotion.empty() && first != std::string::npos && last > first)
    meta.emotion = take.id.substr(first + 1, last - first - 1);
  if (meta.sentence_id.empty()) meta.sentence_id = take.id;
  return meta;
}

[[noreturn]] void Fail(const PrepTake& take, const std::string& what) {
  throw Error("take " + take.id + ", export: " + what);
}

double TakeRate(const PrepTake& take) {
  if (take.head && take.head->rate_hz > 0) return take.head->rate_hz;
  if (take.lab.rate_hz > 0) return take.lab.rate_hz;
  return take.info.rate_hz;
}

// Validates every take before anything is written and returns the corpus frame rate.
double CheckReady(const std::vector<const PrepTake*>& takes) {
  if (takes.empty()) throw Error("export: no takes to export");
  const int fap_count = static_cast<int>(core::MarkerFapIds().size());
  double fps = 0.0;
  std::set<std::string> ids;
  const std::vector<std::string>* names = nullptr;
  for (const PrepTake* take : takes) {
    FACECAP_CHECK(take != nullptr);
    if (!ids.insert(take->id).second) Fail(*take, "the take is listed twice");
    if (!take->head) Fail(*take, "no head-frame markers (run the head frame stage first)");
    const auto frames = take->head->frame_count();
    if (take->faps.rows() != frames || take->faps.cols() != fap_count)
      Fail(*take, "FAPs are " + std::to_string(take->faps.rows()) + " × " + std::to_string(take->faps.cols()) +
                      ", expected " + std::to_string(frames) + " × " + std::to_string(fap_count) +
                      " (run the FAP stage first)");
    if (take->head_pose.rows() != frames || take->head_pose.cols() != 12)
      Fail(*take, "head pose is " + std::to_string(take->head_pose.rows()) + " × " +
                      std::to_string(take->head_pose.cols()) + ", expected " + std::to_string(frames) + " × 12");
    for (const char* tier : {"phones", "visemes"})
      if (!take->labels.FindTier(tier))
        Fail(*take, std::string("no \"") + tier + "\" label tier (run the labels stage first)");
    const double rate = TakeRate(*take);
    if (!(rate > 0)) Fail(*take, "unknown frame rate");
    if (fps == 0.0) fps = rate;
    if (std::abs(rate - fps) > 1e-9 * fps)
      Fail(*take, "frame rate " + io::FormatDouble(rate) + " Hz differs from the corpus's " + io::FormatDouble(fps) + " Hz");
    if (!names) names = &take->head->marker_names;
    if (take->head->marker_names != *names) Fail(*take, "its markers differ from the first take's (names or order)");
  }
  return fps;
}

std::uint64_t Mix(std::uint64_t x) {  // splitmix64 finaliser: spreads nearby seeds apart
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// FNV-1a over the id, keyed by the seed: stable across platforms and library versions (std::hash
// is not), so a corpus split can be reproduced anywhere from (seed, sentence ids).
std::uint64_t SentenceHash(std::uint64_t seed, std::string_view id) {
  std::uint64_t h = 0xcbf29ce484222325ULL ^ Mix(seed);
  for (unsigned char c : id) h = (h ^ c) * 0x100000001b3ULL;
  return Mix(h);
}

// One row of the phones/visemes compound datasets.
struct Segment {
  double start_s;
  double end_s;
  const char* label;
};

void SegmentsDataset(hid_t group, const char* name, const core::LabelTier& tier) {
  const Hid string_type = StringType();
  Hid memory(H5Tcreate(H5T_COMPOUND, sizeof(Segment)), H5Tclose, "create the segment type");
  Check(H5Tinsert(memory.get(), "start_s", HOFFSET(Segment, start_s), H5T_NATIVE_DOUBLE), "build the segment type");
  Check(H5Tinsert(memory.get(), "end_s", HOFFSET(Segment, end_s), H5T_NATIVE_DOUBLE), "build the segment type");
  Check(H5Tinsert(memory.get(), "label", HOFFSET(Segment, label), string_type.get()), "build the segment type");
  std::vector<Segment> rows;
  for (const auto& interval : tier.intervals) rows.push_back({interval.start_s, interval.end_s, interval.label.c_str()});
  // The file keeps the native (packed by the compiler) layout; readers map fields by name.
  Dataset(group, name, memory.get(), memory.get(), {rows.size()}, rows.data());
}

// Row-major float32 copy of a column-major double matrix (HDF5 and NumPy read row-major).
std::vector<float> RowMajorFloat(const Eigen::MatrixXd& m) {
  std::vector<float> out(static_cast<std::size_t>(m.size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      out[static_cast<std::size_t>(r * m.cols() + c)] = static_cast<float>(m(r, c));
  return out;
}

void WriteUtterance(hid_t utterances, const PrepTake& take, const std::string& split) {
  Hid group(H5Gcreate2(utterances, take.id.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
            ("create group /utterances/" + take.id).c_str());
  const core::Take& head = *take.head;
  const auto frames = static_cast<hsize_t>(head.frame_count());
  const auto markers = static_cast<hsize_t>(head.marker_count());
  const std::vector<float> faps = RowMajorFloat(take.faps);
  Dataset(group.get(), "faps", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {frames, static_cast<hsize_t>(take.faps.cols())},
          faps.data());
  // core::Take keeps positions row-major frames × (3·markers): already the T × N × 3 layout.
  Dataset(group.get(), "markers", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {frames, markers, 3}, head.positions.data());
  const std::vector<float> pose = RowMajorFloat(take.head_pose);
  Dataset(group.get(), "head_pose", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {frames, 12}, pose.data());
  Dataset(group.get(), "flags", H5T_STD_U8LE, H5T_NATIVE_UINT8, {frames, markers}, head.flags.data());
  SegmentsDataset(group.get(), "phones", *take.labels.FindTier("phones"));
  SegmentsDataset(group.get(), "visemes", *take.labels.FindTier("visemes"));
  if (const auto* words = take.labels.FindTier("words")) SegmentsDataset(group.get(), "words", *words);

  const TakeMeta meta = Meta(take);
  AttrString(group.get(), "emotion", meta.emotion);
  AttrString(group.get(), "sentence_id", meta.sentence_id);
  AttrString(group.get(), "text", meta.text);
  AttrString(group.get(), "split", split);
  group.Close(("close group /utterances/" + take.id).c_str());
}

// The session's marker → FAP map (eq. 1), so a corpus alone can turn FAPs back into markers.
void WriteFapMap(hid_t file, const core::FapMap& map) {
  Hid group(H5Gcreate2(file, "fap_map", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "create group /fap_map");
  AttrStrings(group.get(), "marker_names", map.marker_names());
  AttrString(group.get(), "layout", map.layout_name());
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m = map.m();
  Dataset(group.get(), "m", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
          {static_cast<hsize_t>(m.rows()), static_cast<hsize_t>(m.cols())}, m.data());
  Dataset(group.get(), "x0", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {static_cast<hsize_t>(map.x0().size())},
          map.x0().data());
  Dataset(group.get(), "f0", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {static_cast<hsize_t>(map.f0().size())},
          map.f0().data());
  group.Close("close group /fap_map");
}

void WriteRoot(hid_t file, const SessionContext& context, const std::vector<const PrepTake*>& takes, double fps) {
  AttrString(file, "format", "facecap-corpus");
  AttrInt(file, "version", kFormatVersion);
  AttrDouble(file, "fps", fps);
  AttrInts(file, "fap_ids", core::MarkerFapIds());
  AttrStrings(file, "marker_names", takes.front()->head->marker_names);
  std::vector<std::string> classes;
  if (context.visemes)
    for (int c = 0; c < context.visemes->class_count(); ++c) classes.push_back(context.visemes->class_name(c));
  AttrStrings(file, "viseme_classes", classes);
  if (!context.info.name.empty()) AttrString(file, "session", context.info.name);
  // FAPU as a group of attributes so readers address them by name (f["fapu"].attrs["mw0"]).
  Hid fapu(H5Gcreate2(file, "fapu", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "create group /fapu");
  if (context.fapu) {
    AttrDouble(fapu.get(), "irisd0", context.fapu->irisd0);
    AttrDouble(fapu.get(), "es0", context.fapu->es0);
    AttrDouble(fapu.get(), "ens0", context.fapu->ens0);
    AttrDouble(fapu.get(), "mns0", context.fapu->mns0);
    AttrDouble(fapu.get(), "mw0", context.fapu->mw0);
  }
  fapu.Close("close group /fapu");
  if (context.fap_map) WriteFapMap(file, *context.fap_map);
}

std::vector<std::string> FapHeader() {
  std::vector<std::string> header;
  for (int id : core::MarkerFapIds()) header.push_back("fap" + std::to_string(id));
  return header;
}

void CreateDir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw IoError("cannot create " + dir.string() + ": " + ec.message());
}

}  // namespace

void ExportOptions::Check() const {
  CheckOption(test_sentences_per_emotion >= 0, "export", "test_sentences_per_emotion", test_sentences_per_emotion,
              "must be >= 0");
}

std::map<std::string, std::string> AssignSplits(const std::vector<const PrepTake*>& takes, const ExportOptions& options) {
  options.Check();
  std::map<std::string, std::set<std::string>> sentences;  // emotion → distinct sentence ids
  for (const PrepTake* take : takes) {
    const TakeMeta meta = Meta(*take);
    sentences[meta.emotion].insert(meta.sentence_id);
  }
  std::map<std::string, std::set<std::string>> test;  // emotion → held-out sentence ids
  for (const auto& [emotion, ids] : sentences) {
    std::vector<std::pair<std::uint64_t, std::string>> ranked;
    for (const auto& id : ids) ranked.emplace_back(SentenceHash(options.split_seed, id), id);
    std::sort(ranked.begin(), ranked.end());
    const auto count = static_cast<int>(ranked.size());
    const int n = std::min(options.test_sentences_per_emotion, std::max(0, count - 1));
    for (int i = 0; i < n; ++i) test[emotion].insert(ranked[static_cast<std::size_t>(i)].second);
  }
  std::map<std::string, std::string> splits;
  for (const PrepTake* take : takes) {
    const TakeMeta meta = Meta(*take);
    splits[take->id] = test[meta.emotion].count(meta.sentence_id) ? "test" : "train";
  }
  return splits;
}

void WriteCorpusH5(const fs::path& out, const SessionContext& context, const std::vector<const PrepTake*>& takes,
                   const ExportOptions& options) {
  options.Check();
  const double fps = CheckReady(takes);
  const auto splits = AssignSplits(takes, options);
  if (!out.parent_path().empty()) CreateDir(out.parent_path());
  // Named as every atomic writer names its temporary (beside `out`, so the rename stays within one
  // file system), so that one a killed prep left is known as ours and removed here.
  io::RemoveStaleTemporaries(out);
  const fs::path temp = io::TemporaryPathFor(out);
  const QuietHdf5 quiet;
  try {
    Hid file(H5Fcreate(temp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
             ("create " + temp.string()).c_str());
    WriteRoot(file.get(), context, takes, fps);
    Hid utterances(H5Gcreate2(file.get(), "utterances", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
                   "create group /utterances");
    for (const PrepTake* take : takes) WriteUtterance(utterances.get(), *take, splits.at(take->id));
    utterances.Close("close group /utterances");
    Check(H5Fflush(file.get(), H5F_SCOPE_GLOBAL), "flush " + temp.string());
    file.Close(("write " + temp.string() + " (disk full?)").c_str());
    // H5Fclose does not sync; without it a crash after the rename could leave a truncated corpus.
    if (const int fd = ::open(temp.c_str(), O_RDONLY); fd >= 0) {
      const int synced = ::fsync(fd);
      ::close(fd);
      if (synced != 0) throw IoError("cannot sync " + temp.string());
    }
    std::error_code ec;
    fs::rename(temp, out, ec);
    if (ec) throw IoError("cannot rename " + temp.string() + " to " + out.string() + ": " + ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(temp, ignored);
    throw;
  }
}

void WriteFapFiles(const fs::path& dir, const SessionContext& /*context*/, const std::vector<const PrepTake*>& takes,
                   const ExportOptions& options) {
  options.Check();
  const double fps = CheckReady(takes);
  CreateDir(dir);
  const std::vector<int> ids = core::MarkerFapIds();
  for (const PrepTake* take : takes) {
    core::FapSequence sequence(take->faps.rows(), fps);
    sequence.name = take->id;
    sequence.comments.push_back(" facecap corpus export: take " + take->id + ", 38 marker FAPs in FAPU");
    for (Eigen::Index f = 0; f < take->faps.rows(); ++f)
      for (std::size_t k = 0; k < ids.size(); ++k) {
        const double value = take->faps(f, static_cast<Eigen::Index>(k));
        if (std::isfinite(value)) sequence.Set(f, ids[k], value);
      }
    io::WriteFap(sequence, dir / (take->id + ".fap"));
  }
}

void WriteCorpusCsv(const fs::path& dir, const SessionContext& /*context*/, const std::vector<const PrepTake*>& takes,
                    const ExportOptions& options) {
  options.Check();
  const double fps = CheckReady(takes);
  const auto splits = AssignSplits(takes, options);
  CreateDir(dir);
  std::string header = "frame,time_s";
  for (const auto& name : FapHeader()) header += "," + name;
  header += "\n";
  std::string index = "id,emotion,sentence,split,frames\n";
  for (const PrepTake* take : takes) {
    std::string csv = header;
    for (Eigen::Index f = 0; f < take->faps.rows(); ++f) {
      csv += std::to_string(f) + "," + io::FormatDouble(static_cast<double>(f) / fps);
      for (Eigen::Index c = 0; c < take->faps.cols(); ++c) {
        csv += ",";
        if (std::isfinite(take->faps(f, c))) csv += io::FormatDouble(take->faps(f, c));
      }
      csv += "\n";
    }
    io::WriteFileAtomically(dir / (take->id + ".csv"), csv);
    const TakeMeta meta = Meta(*take);
    index += take->id + "," + meta.emotion + "," + meta.sentence_id + "," + splits.at(take->id) + "," +
             std::to_string(take->faps.rows()) + "\n";
  }
  io::WriteFileAtomically(dir / "utterances.csv", index);
}

}  // namespace facecap::prep
