#include "prep/corpus_reader.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/io/file_util.h"
#include "core/mpeg4/fap_table.h"
#include "prep/hdf5_util.h"

namespace facecap::prep {
namespace {

using namespace h5;  // NOLINT: the HDF5 helpers are this file's vocabulary

constexpr int kNewestVersion = 1;

// Every complaint names the corpus file and the HDF5 object.
class Reader {
 public:
  explicit Reader(std::filesystem::path path) : path_(std::move(path)) {}

  [[noreturn]] void Fail(const std::string& object, const std::string& expected) const {
    throw FormatError(path_.string(), {}, object + ": " + expected);
  }

  bool HasAttr(hid_t owner, const char* name) const { return H5Aexists(owner, name) > 0; }

  Hid OpenAttr(hid_t owner, const std::string& object, const char* name) const {
    if (!HasAttr(owner, name)) Fail(object, std::string("missing attribute \"") + name + "\"");
    return Hid(H5Aopen(owner, name, H5P_DEFAULT), H5Aclose, "open an attribute");
  }

  // Element count of a simple dataspace (scalar = 1), with its dimensions.
  std::vector<hsize_t> Dims(hid_t space) const {
    const int rank = H5Sget_simple_extent_ndims(space);
    std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
    if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    return dims;
  }

  std::vector<std::string> Strings(hid_t owner, const std::string& object, const char* name) const {
    const Hid attr = OpenAttr(owner, object, name);
    const Hid file_type(H5Aget_type(attr.get()), H5Tclose, "read an attribute type");
    const std::string where = object + " attribute \"" + name + "\"";
    if (H5Tget_class(file_type.get()) != H5T_STRING || H5Tis_variable_str(file_type.get()) <= 0)
      Fail(where, "expected variable-length strings");
    const Hid space(H5Aget_space(attr.get()), H5Sclose, "read an attribute space");
    hsize_t count = 1;
    for (hsize_t d : Dims(space.get())) count *= d;
    if (count > (1u << 20)) Fail(where, "expected at most 2^20 strings");
    std::vector<char*> raw(count, nullptr);
    const Hid type = StringType();
    Check(H5Aread(attr.get(), type.get(), raw.data()), "read " + where);
    std::vector<std::string> out;
    for (char* s : raw) out.emplace_back(s ? s : "");
    H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, raw.data());
    return out;
  }

  std::string String(hid_t owner, const std::string& object, const char* name) const {
    auto values = Strings(owner, object, name);
    if (values.size() != 1) Fail(object + " attribute \"" + name + "\"", "expected one string");
    return values.front();
  }

  template <typename T>
  std::vector<T> Numbers(hid_t owner, const std::string& object, const char* name, hid_t memory_type) const {
    const Hid attr = OpenAttr(owner, object, name);
    const Hid file_type(H5Aget_type(attr.get()), H5Tclose, "read an attribute type");
    const auto cls = H5Tget_class(file_type.get());
    if (cls != H5T_INTEGER && cls != H5T_FLOAT)
      Fail(object + " attribute \"" + name + "\"", "expected numbers");
    const Hid space(H5Aget_space(attr.get()), H5Sclose, "read an attribute space");
    hsize_t count = 1;
    for (hsize_t d : Dims(space.get())) count *= d;
    if (count > (1u << 20)) Fail(object + " attribute \"" + name + "\"", "expected at most 2^20 numbers");
    std::vector<T> out(count);
    Check(H5Aread(attr.get(), memory_type, out.data()), std::string("read attribute ") + name);
    return out;
  }

  double Double(hid_t owner, const std::string& object, const char* name) const {
    const auto values = Numbers<double>(owner, object, name, H5T_NATIVE_DOUBLE);
    if (values.size() != 1) Fail(object + " attribute \"" + name + "\"", "expected one number");
    return values.front();
  }

  // A numeric dataset of exactly `expected` dimensions (0 = any size, returned in `dims`),
  // converted to `memory_type`.
  template <typename T>
  std::vector<T> Numeric(hid_t group, const std::string& object, const char* name, hid_t memory_type,
                         std::vector<hsize_t>& dims) const {
    const std::string where = object + "/" + name;
    if (H5Lexists(group, name, H5P_DEFAULT) <= 0) Fail(where, "missing dataset");
    const Hid set(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose, "open a dataset");
    const Hid file_type(H5Dget_type(set.get()), H5Tclose, "read a dataset type");
    const auto cls = H5Tget_class(file_type.get());
    if (cls != H5T_INTEGER && cls != H5T_FLOAT) Fail(where, "expected a numeric dataset");
    const Hid space(H5Dget_space(set.get()), H5Sclose, "read a dataset space");
    const auto actual = Dims(space.get());
    if (actual.size() != dims.size()) Fail(where, "expected rank " + std::to_string(dims.size()) + ", found " +
                                                      std::to_string(actual.size()));
    hsize_t count = 1;
    for (std::size_t d = 0; d < dims.size(); ++d) {
      if (dims[d] != 0 && actual[d] != dims[d])
        Fail(where, "expected dimension " + std::to_string(d) + " = " + std::to_string(dims[d]) + ", found " +
                        std::to_string(actual[d]));
      count *= actual[d];
    }
    // A corpus is at most a few GB; a lying header must not make us allocate more.
    if (count > (hsize_t{1} << 32)) Fail(where, "expected fewer than 2^32 elements");
    dims = actual;
    std::vector<T> out(count);
    if (count > 0) Check(H5Dread(set.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()), "read " + where);
    return out;
  }

  std::vector<CorpusSegment> Segments(hid_t group, const std::string& object, const char* name, bool required,
                                      double duration_s) const {
    const std::string where = object + "/" + name;
    if (H5Lexists(group, name, H5P_DEFAULT) <= 0) {
      if (required) Fail(where, "missing label table");
      return {};
    }
    struct Row {
      double start_s;
      double end_s;
      char* label;
    };
    const Hid set(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose, "open a dataset");
    const Hid space(H5Dget_space(set.get()), H5Sclose, "read a dataset space");
    const auto dims = Dims(space.get());
    if (dims.size() != 1) Fail(where, "expected a one-dimensional table");
    if (dims[0] > (1u << 24)) Fail(where, "expected fewer than 2^24 rows");
    const Hid file_type(H5Dget_type(set.get()), H5Tclose, "read a dataset type");
    if (H5Tget_class(file_type.get()) != H5T_COMPOUND) Fail(where, "expected a compound {start_s, end_s, label} table");
    for (const char* field : {"start_s", "end_s", "label"})
      if (H5Tget_member_index(file_type.get(), field) < 0) Fail(where, std::string("missing field \"") + field + "\"");
    const Hid string_type = StringType();
    Hid memory(H5Tcreate(H5T_COMPOUND, sizeof(Row)), H5Tclose, "create the segment type");
    Check(H5Tinsert(memory.get(), "start_s", HOFFSET(Row, start_s), H5T_NATIVE_DOUBLE), "build the segment type");
    Check(H5Tinsert(memory.get(), "end_s", HOFFSET(Row, end_s), H5T_NATIVE_DOUBLE), "build the segment type");
    Check(H5Tinsert(memory.get(), "label", HOFFSET(Row, label), string_type.get()), "build the segment type");
    std::vector<Row> rows(dims[0]);
    if (!rows.empty())
      Check(H5Dread(set.get(), memory.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()), "read " + where);
    std::vector<CorpusSegment> out;
    out.reserve(rows.size());
    for (const Row& row : rows) out.push_back({row.start_s, row.end_s, row.label ? row.label : ""});
    if (!rows.empty()) H5Dvlen_reclaim(memory.get(), space.get(), H5P_DEFAULT, rows.data());
    // Tolerance: label times are take time in seconds, written from the same doubles.
    const double tolerance = 1e-6;
    for (std::size_t i = 0; i < out.size(); ++i) {
      const auto& s = out[i];
      const std::string row = where + " row " + std::to_string(i);
      if (!std::isfinite(s.start_s) || !std::isfinite(s.end_s) || s.end_s < s.start_s)
        Fail(row, "expected finite times with start_s <= end_s");
      if (i > 0 && std::abs(s.start_s - out[i - 1].end_s) > tolerance)
        Fail(row, "expected to start where row " + std::to_string(i - 1) + " ends (" +
                      io::FormatDouble(out[i - 1].end_s) + " s)");
    }
    if (required && (out.empty() || std::abs(out.front().start_s) > tolerance ||
                     out.back().end_s < duration_s - 1.0 / 1000.0))
      Fail(where, "expected rows covering [0, " + io::FormatDouble(duration_s) + "] s");
    return out;
  }

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

void ReadUtterance(const Reader& reader, hid_t group, const std::string& id, const Corpus& corpus,
                   const CorpusReadOptions& options, CorpusUtterance& u) {
  const std::string object = "/utterances/" + id;
  u.id = id;
  u.split = reader.String(group, object, "split");
  if (u.split != "train" && u.split != "test")
    reader.Fail(object + " attribute \"split\"", "expected \"train\" or \"test\", found \"" + u.split + "\"");
  const auto fap_count = static_cast<hsize_t>(corpus.fap_ids.size());
  std::vector<hsize_t> dims{0, fap_count};
  const auto faps = reader.Numeric<double>(group, object, "faps", H5T_NATIVE_DOUBLE, dims);
  const auto frames = static_cast<Eigen::Index>(dims[0]);
  if (frames == 0) reader.Fail(object + "/faps", "expected at least one frame");
  u.faps = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      faps.data(), frames, static_cast<Eigen::Index>(fap_count));
  if (options.markers) {
    const auto markers = static_cast<hsize_t>(corpus.marker_names.size());
    std::vector<hsize_t> marker_dims{dims[0], markers, 3};
    const auto positions = reader.Numeric<float>(group, object, "markers", H5T_NATIVE_FLOAT, marker_dims);
    u.markers = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        positions.data(), frames, static_cast<Eigen::Index>(3 * markers));
    std::vector<hsize_t> flag_dims{dims[0], markers};
    u.flags = reader.Numeric<std::uint8_t>(group, object, "flags", H5T_NATIVE_UINT8, flag_dims);
  }
  const double duration = static_cast<double>(frames) / corpus.fps;
  u.phones = reader.Segments(group, object, "phones", true, duration);
  u.visemes = reader.Segments(group, object, "visemes", true, duration);
  u.words = reader.Segments(group, object, "words", false, duration);
  std::map<std::string, int> class_index;
  for (std::size_t c = 0; c < corpus.viseme_classes.size(); ++c) class_index[corpus.viseme_classes[c]] = static_cast<int>(c);
  for (std::size_t i = 0; i < u.visemes.size(); ++i) {
    const auto it = class_index.find(u.visemes[i].label);
    if (it == class_index.end())
      reader.Fail(object + "/visemes row " + std::to_string(i),
                  "expected a viseme class of the corpus (root attribute viseme_classes), found \"" +
                      u.visemes[i].label + "\"");
    u.viseme_class.push_back(it->second);
  }
}

}  // namespace

core::FapMap CorpusFapMap::ToFapMap(const core::Fapu& fapu) const {
  return core::FapMap(marker_names, m, x0, f0, fapu, layout);
}

std::vector<std::string> Corpus::Emotions() const {
  std::vector<std::string> out;
  for (const auto& u : utterances)
    if (std::find(out.begin(), out.end(), u.emotion) == out.end()) out.push_back(u.emotion);
  return out;
}

std::vector<const CorpusUtterance*> Corpus::Select(const std::string& emotion, const std::string& split) const {
  std::vector<const CorpusUtterance*> out;
  for (const auto& u : utterances)
    if (u.emotion == emotion && (split.empty() || u.split == split)) out.push_back(&u);
  return out;
}

Corpus ReadCorpus(const std::filesystem::path& path, const CorpusReadOptions& options) {
  const QuietHdf5 quiet;
  const Reader reader(path);
  if (!std::filesystem::is_regular_file(path)) throw IoError("cannot open corpus " + path.string() + ": no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0)
    throw FormatError(path.string(), {}, "an HDF5 file (facecap corpus.h5, docs/corpus-format.md)");
  const Hid file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, ("open " + path.string()).c_str());
  Corpus corpus;
  corpus.path = path;
  const std::string format = reader.String(file.get(), "/", "format");
  if (format != "facecap-corpus") reader.Fail("/ attribute \"format\"", "expected \"facecap-corpus\", found \"" + format + "\"");
  const auto version = reader.Numbers<int>(file.get(), "/", "version", H5T_NATIVE_INT);
  if (version.size() != 1 || version[0] < 1 || version[0] > kNewestVersion)
    reader.Fail("/ attribute \"version\"", "expected version 1 (this facecap reads corpus versions up to " +
                                               std::to_string(kNewestVersion) + ")");
  corpus.version = version[0];
  corpus.fps = reader.Double(file.get(), "/", "fps");
  if (!(corpus.fps > 0 && corpus.fps < 1e5)) reader.Fail("/ attribute \"fps\"", "expected a frame rate in (0, 1e5) Hz");
  corpus.fap_ids = reader.Numbers<int>(file.get(), "/", "fap_ids", H5T_NATIVE_INT);
  if (corpus.fap_ids != core::MarkerFapIds())
    reader.Fail("/ attribute \"fap_ids\"", "expected the 38 marker FAPs 3–18, 31–42, 51–60 in that order");
  corpus.marker_names = reader.Strings(file.get(), "/", "marker_names");
  corpus.viseme_classes = reader.Strings(file.get(), "/", "viseme_classes");
  if (corpus.viseme_classes.empty()) reader.Fail("/ attribute \"viseme_classes\"", "expected at least one class");
  if (reader.HasAttr(file.get(), "session")) corpus.session = reader.String(file.get(), "/", "session");

  if (H5Lexists(file.get(), "fapu", H5P_DEFAULT) > 0) {
    const Hid fapu(H5Gopen2(file.get(), "fapu", H5P_DEFAULT), H5Gclose, "open /fapu");
    if (reader.HasAttr(fapu.get(), "mw0")) {
      core::Fapu f;
      f.irisd0 = reader.Double(fapu.get(), "/fapu", "irisd0");
      f.es0 = reader.Double(fapu.get(), "/fapu", "es0");
      f.ens0 = reader.Double(fapu.get(), "/fapu", "ens0");
      f.mns0 = reader.Double(fapu.get(), "/fapu", "mns0");
      f.mw0 = reader.Double(fapu.get(), "/fapu", "mw0");
      try {
        f.Check();
      } catch (const OptionsError& e) {
        reader.Fail("/fapu", std::string("expected five positive distances: ") + e.what());
      }
      corpus.fapu = f;
    }
  }
  if (H5Lexists(file.get(), "fap_map", H5P_DEFAULT) > 0) {
    const Hid group(H5Gopen2(file.get(), "fap_map", H5P_DEFAULT), H5Gclose, "open /fap_map");
    CorpusFapMap map;
    map.marker_names = reader.Strings(group.get(), "/fap_map", "marker_names");
    if (reader.HasAttr(group.get(), "layout")) map.layout = reader.String(group.get(), "/fap_map", "layout");
    const auto n3 = static_cast<hsize_t>(3 * map.marker_names.size());
    const auto rows = static_cast<hsize_t>(corpus.fap_ids.size());
    std::vector<hsize_t> dims{rows, n3};
    const auto m = reader.Numeric<double>(group.get(), "/fap_map", "m", H5T_NATIVE_DOUBLE, dims);
    map.m = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        m.data(), static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(n3));
    dims = {n3};
    const auto x0 = reader.Numeric<double>(group.get(), "/fap_map", "x0", H5T_NATIVE_DOUBLE, dims);
    map.x0 = Eigen::Map<const Eigen::VectorXd>(x0.data(), static_cast<Eigen::Index>(n3));
    dims = {rows};
    const auto f0 = reader.Numeric<double>(group.get(), "/fap_map", "f0", H5T_NATIVE_DOUBLE, dims);
    map.f0 = Eigen::Map<const Eigen::VectorXd>(f0.data(), static_cast<Eigen::Index>(rows));
    if (!map.m.allFinite() || !map.x0.allFinite() || !map.f0.allFinite())
      reader.Fail("/fap_map", "expected finite m, x0 and f0");
    corpus.fap_map = std::move(map);
  }

  if (H5Lexists(file.get(), "utterances", H5P_DEFAULT) <= 0) reader.Fail("/utterances", "missing group");
  const Hid utterances(H5Gopen2(file.get(), "utterances", H5P_DEFAULT), H5Gclose, "open /utterances");
  H5G_info_t info{};
  Check(H5Gget_info(utterances.get(), &info), "list /utterances");
  std::vector<std::string> ids;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t size = H5Lget_name_by_idx(utterances.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (size < 0 || size > 4096) reader.Fail("/utterances", "expected utterance names under 4096 bytes");
    std::string name(static_cast<std::size_t>(size), '\0');
    H5Lget_name_by_idx(utterances.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1, H5P_DEFAULT);
    ids.push_back(name);
  }
  std::sort(ids.begin(), ids.end());
  for (const auto& id : ids) {
    const Hid group(H5Gopen2(utterances.get(), id.c_str(), H5P_DEFAULT), H5Gclose, ("open /utterances/" + id).c_str());
    const std::string emotion = reader.String(group.get(), "/utterances/" + id, "emotion");
    if (options.emotion && emotion != *options.emotion) continue;
    CorpusUtterance u;
    u.emotion = emotion;
    u.sentence_id = reader.String(group.get(), "/utterances/" + id, "sentence_id");
    u.text = reader.String(group.get(), "/utterances/" + id, "text");
    ReadUtterance(reader, group.get(), id, corpus, options, u);
    corpus.utterances.push_back(std::move(u));
  }
  return corpus;
}

}  // namespace facecap::prep
