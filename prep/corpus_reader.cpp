#include "prep/corpus_reader.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <type_traits>

#include "core/io/file_util.h"
#include "core/mpeg4/fap_table.h"
#include "prep/h5_file.h"

namespace facecap::prep {
namespace {

using h5read::Attribute;
using h5read::Datatype;
using h5read::Object;

constexpr int kNewestVersion = 1;
// Sane limits of one corpus, far above a recording session (2^24 frames are 77 hours at 60 Hz);
// they are checked before anything is allocated, and the stored bytes are checked against the
// file's real size as well, so a header that lies cannot make the reader allocate more.
constexpr std::uint64_t kMaxFrames = std::uint64_t{1} << 24;
constexpr std::uint64_t kMaxMarkers = 4096;
constexpr std::uint64_t kMaxLabelRows = std::uint64_t{1} << 22;
constexpr std::uint64_t kMaxStrings = std::uint64_t{1} << 16;

// Every complaint names the corpus file and the HDF5 object.
class Reader {
 public:
  Reader(std::unique_ptr<h5read::FileBytes> bytes, const std::string& name) : file_(std::move(bytes), name) {}

  [[noreturn]] void Fail(const std::string& object, const std::string& expected) const {
    throw FormatError(file_.name(), {}, object + ": " + expected);
  }

  h5read::File& file() { return file_; }

  const Attribute& Attr(const Object& owner, const char* name) const {
    const Attribute* attribute = owner.FindAttribute(name);
    if (!attribute) Fail(owner.path, std::string("missing attribute \"") + name + "\"");
    return *attribute;
  }

  std::vector<std::string> Strings(const Object& owner, const char* name) {
    const Attribute& attribute = Attr(owner, name);
    if (attribute.space.count() > kMaxStrings)
      Fail(owner.path + " attribute \"" + name + "\"", "expected at most " + std::to_string(kMaxStrings) + " strings");
    return file_.Strings(owner, attribute);
  }

  std::string String(const Object& owner, const char* name) {
    auto values = Strings(owner, name);
    if (values.size() != 1) Fail(owner.path + " attribute \"" + name + "\"", "expected one string");
    return values.front();
  }

  std::vector<double> Numbers(const Object& owner, const char* name) { return file_.Doubles(owner, Attr(owner, name)); }

  double Double(const Object& owner, const char* name) {
    const auto values = Numbers(owner, name);
    if (values.size() != 1) Fail(owner.path + " attribute \"" + name + "\"", "expected one number");
    return values.front();
  }

  std::vector<int> Ints(const Object& owner, const char* name) {
    std::vector<int> out;
    for (double v : Numbers(owner, name)) {
      if (!(std::abs(v) < 2147483648.0) || v != std::floor(v))
        Fail(owner.path + " attribute \"" + name + "\"", "expected integers, found " + io::FormatDouble(v));
      out.push_back(static_cast<int>(v));
    }
    return out;
  }

  // The links of a group, each opened: name → object.
  std::map<std::string, Object> Children(const Object& group) {
    std::map<std::string, Object> out;
    for (const auto& [name, address] : file_.Links(group))
      out.emplace(name, file_.Open(address, (group.path == "/" ? "/" : group.path + "/") + name));
    return out;
  }

  static const Object* Find(const std::map<std::string, Object>& children, const char* name) {
    const auto it = children.find(name);
    return it == children.end() ? nullptr : &it->second;
  }

  const Object& Group(const std::map<std::string, Object>& children, const std::string& parent,
                      const char* name) const {
    const Object* group = Find(children, name);
    if (!group) Fail((parent == "/" ? "/" : parent + "/") + name, "missing group");
    if (!group->is_group()) Fail(group->path, "expected a group");
    return *group;
  }

  // A numeric dataset of exactly `dims` dimensions (0 = any size, returned in `dims`), each
  // dimension at most `limits[d]`, converted to T. The stored bytes are checked before they are
  // read (File::RawData), so what is allocated is what the file holds.
  template <typename T>
  std::vector<T> Numeric(const std::map<std::string, Object>& children, const std::string& parent, const char* name,
                         std::vector<std::uint64_t>& dims, const std::vector<std::uint64_t>& limits) {
    const std::string where = parent + "/" + name;
    const Object* set = Find(children, name);
    if (!set) Fail(where, "missing dataset");
    if (!set->is_dataset()) Fail(where, "expected a dataset");
    const Datatype& type = *set->type;
    if (!type.numeric()) Fail(where, "expected a numeric dataset, found " + type.Describe());
    const auto& actual = set->space->dims;
    if (actual.size() != dims.size())
      Fail(where, "expected rank " + std::to_string(dims.size()) + ", found " + std::to_string(actual.size()));
    for (std::size_t d = 0; d < dims.size(); ++d) {
      if (dims[d] != 0 && actual[d] != dims[d])
        Fail(where, "expected dimension " + std::to_string(d) + " = " + std::to_string(dims[d]) + ", found " +
                        std::to_string(actual[d]));
      if (actual[d] > limits[d])
        Fail(where, "dimension " + std::to_string(d) + " is " + std::to_string(actual[d]) + ", expected at most " +
                        std::to_string(limits[d]));
    }
    dims = actual;
    const std::vector<std::uint8_t> bytes = file_.RawData(*set);
    const std::size_t count = bytes.size() / std::max<std::uint32_t>(type.size, 1);
    std::vector<T> out(count);
    if constexpr (std::is_same_v<T, float>) {
      if (type.type_class == Datatype::Class::kFloat && type.size == 4) {
        // The file is little-endian IEEE, as is every platform facecap builds on.
        std::memcpy(out.data(), bytes.data(), bytes.size());
        return out;
      }
    }
    for (std::size_t i = 0; i < count; ++i) {
      const double value = h5read::NumberAt(type, &bytes[i * type.size]);
      if constexpr (std::is_integral_v<T>) {
        if (type.type_class != Datatype::Class::kInteger || value < 0 || value > 255)
          Fail(where + " value " + std::to_string(i), "expected an integer in [0, 255]");
      }
      out[i] = static_cast<T>(value);
    }
    return out;
  }

  std::vector<CorpusSegment> Segments(const std::map<std::string, Object>& children, const std::string& parent,
                                      const char* name, bool required, double duration_s) {
    const std::string where = parent + "/" + name;
    const Object* set = Find(children, name);
    if (!set) {
      if (required) Fail(where, "missing label table");
      return {};
    }
    if (!set->is_dataset()) Fail(where, "expected a label table dataset");
    const auto& dims = set->space->dims;
    if (dims.size() != 1) Fail(where, "expected a one-dimensional table");
    if (dims[0] > kMaxLabelRows) Fail(where, "expected at most " + std::to_string(kMaxLabelRows) + " rows");
    const Datatype& type = *set->type;
    if (type.type_class != Datatype::Class::kCompound) Fail(where, "expected a compound {start_s, end_s, label} table");
    const Datatype::Member* fields[3] = {type.FindMember("start_s"), type.FindMember("end_s"),
                                         type.FindMember("label")};
    const char* field_names[3] = {"start_s", "end_s", "label"};
    for (int f = 0; f < 3; ++f)
      if (!fields[f]) Fail(where, std::string("missing field \"") + field_names[f] + "\"");
    if (!fields[0]->type.numeric() || !fields[1]->type.numeric())
      Fail(where, "expected numeric start_s and end_s fields");
    if (fields[2]->type.type_class != Datatype::Class::kVlenString) Fail(where, "expected a string label field");
    const std::vector<std::uint8_t> bytes = file_.RawData(*set);
    std::vector<CorpusSegment> out;
    out.reserve(static_cast<std::size_t>(dims[0]));
    for (std::size_t i = 0; i < dims[0]; ++i) {
      const std::uint8_t* row = &bytes[i * type.size];
      const std::uint64_t label_offset = *set->storage->address + i * type.size + fields[2]->offset;
      out.push_back({h5read::NumberAt(fields[0]->type, row + fields[0]->offset),
                     h5read::NumberAt(fields[1]->type, row + fields[1]->offset),
                     file_.VlenString(row + fields[2]->offset, label_offset, where + " row " + std::to_string(i))});
    }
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
    if (required &&
        (out.empty() || std::abs(out.front().start_s) > tolerance || out.back().end_s < duration_s - 1.0 / 1000.0))
      Fail(where, "expected rows covering [0, " + io::FormatDouble(duration_s) + "] s");
    return out;
  }

 private:
  h5read::File file_;
};

void ReadUtterance(Reader& reader, const Object& group, const Corpus& corpus, const CorpusReadOptions& options,
                   CorpusUtterance& u) {
  const std::string& object = group.path;
  u.split = reader.String(group, "split");
  if (u.split != "train" && u.split != "test")
    reader.Fail(object + " attribute \"split\"", "expected \"train\" or \"test\", found \"" + u.split + "\"");
  const auto children = reader.Children(group);
  const auto fap_count = static_cast<std::uint64_t>(corpus.fap_ids.size());
  const auto markers = static_cast<std::uint64_t>(corpus.marker_names.size());
  std::vector<std::uint64_t> dims{0, fap_count};
  const auto faps = reader.Numeric<double>(children, object, "faps", dims, {kMaxFrames, fap_count});
  const auto frames = static_cast<Eigen::Index>(dims[0]);
  if (frames == 0) reader.Fail(object + "/faps", "expected at least one frame");
  u.faps = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      faps.data(), frames, static_cast<Eigen::Index>(fap_count));
  if (options.markers) {
    std::vector<std::uint64_t> marker_dims{dims[0], markers, 3};
    const auto positions = reader.Numeric<float>(children, object, "markers", marker_dims, {kMaxFrames, markers, 3});
    u.markers = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        positions.data(), frames, static_cast<Eigen::Index>(3 * markers));
    std::vector<std::uint64_t> flag_dims{dims[0], markers};
    u.flags = reader.Numeric<std::uint8_t>(children, object, "flags", flag_dims, {kMaxFrames, markers});
  }
  const double duration = static_cast<double>(frames) / corpus.fps;
  u.phones = reader.Segments(children, object, "phones", true, duration);
  u.visemes = reader.Segments(children, object, "visemes", true, duration);
  u.words = reader.Segments(children, object, "words", false, duration);
  std::map<std::string, int> class_index;
  for (std::size_t c = 0; c < corpus.viseme_classes.size(); ++c)
    class_index[corpus.viseme_classes[c]] = static_cast<int>(c);
  for (std::size_t i = 0; i < u.visemes.size(); ++i) {
    const auto it = class_index.find(u.visemes[i].label);
    if (it == class_index.end())
      reader.Fail(object + "/visemes row " + std::to_string(i),
                  "expected a viseme class of the corpus (root attribute viseme_classes), found \"" +
                      u.visemes[i].label + "\"");
    u.viseme_class.push_back(it->second);
  }
}

void ReadFapMap(Reader& reader, const Object& group, const Corpus& corpus, CorpusFapMap& map) {
  map.marker_names = reader.Strings(group, "marker_names");
  if (map.marker_names.size() > kMaxMarkers)
    reader.Fail("/fap_map attribute \"marker_names\"", "expected at most " + std::to_string(kMaxMarkers) + " markers");
  if (group.FindAttribute("layout")) map.layout = reader.String(group, "layout");
  const auto children = reader.Children(group);
  const auto n3 = static_cast<std::uint64_t>(3 * map.marker_names.size());
  const auto rows = static_cast<std::uint64_t>(corpus.fap_ids.size());
  std::vector<std::uint64_t> dims{rows, n3};
  const auto m = reader.Numeric<double>(children, "/fap_map", "m", dims, {rows, n3});
  map.m = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      m.data(), static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(n3));
  dims = {n3};
  const auto x0 = reader.Numeric<double>(children, "/fap_map", "x0", dims, {n3});
  map.x0 = Eigen::Map<const Eigen::VectorXd>(x0.data(), static_cast<Eigen::Index>(n3));
  dims = {rows};
  const auto f0 = reader.Numeric<double>(children, "/fap_map", "f0", dims, {rows});
  map.f0 = Eigen::Map<const Eigen::VectorXd>(f0.data(), static_cast<Eigen::Index>(rows));
  if (!map.m.allFinite() || !map.x0.allFinite() || !map.f0.allFinite())
    reader.Fail("/fap_map", "expected finite m, x0 and f0");
}

Corpus Read(Reader& reader, const std::filesystem::path& path, const CorpusReadOptions& options) {
  Corpus corpus;
  corpus.path = path;
  const Object root = reader.file().Root();
  if (!root.is_group()) reader.Fail("/", "expected the root group");
  const std::string format = reader.String(root, "format");
  if (format != "facecap-corpus")
    reader.Fail("/ attribute \"format\"", "expected \"facecap-corpus\", found \"" + format + "\"");
  const auto version = reader.Ints(root, "version");
  if (version.size() != 1 || version[0] < 1 || version[0] > kNewestVersion)
    reader.Fail("/ attribute \"version\"",
                "expected version 1 (this facecap reads corpus versions up to " + std::to_string(kNewestVersion) + ")");
  corpus.version = version[0];
  corpus.fps = reader.Double(root, "fps");
  if (!(corpus.fps > 0 && corpus.fps < 1e5)) reader.Fail("/ attribute \"fps\"", "expected a frame rate in (0, 1e5) Hz");
  corpus.fap_ids = reader.Ints(root, "fap_ids");
  if (corpus.fap_ids != core::MarkerFapIds())
    reader.Fail("/ attribute \"fap_ids\"", "expected the 38 marker FAPs 3–18, 31–42, 51–60 in that order");
  corpus.marker_names = reader.Strings(root, "marker_names");
  if (corpus.marker_names.size() > kMaxMarkers)
    reader.Fail("/ attribute \"marker_names\"", "expected at most " + std::to_string(kMaxMarkers) + " markers");
  corpus.viseme_classes = reader.Strings(root, "viseme_classes");
  if (corpus.viseme_classes.empty()) reader.Fail("/ attribute \"viseme_classes\"", "expected at least one class");
  if (root.FindAttribute("session")) corpus.session = reader.String(root, "session");

  const auto top = reader.Children(root);
  if (const Object* fapu = Reader::Find(top, "fapu"); fapu && fapu->FindAttribute("mw0")) {
    core::Fapu f;
    f.irisd0 = reader.Double(*fapu, "irisd0");
    f.es0 = reader.Double(*fapu, "es0");
    f.ens0 = reader.Double(*fapu, "ens0");
    f.mns0 = reader.Double(*fapu, "mns0");
    f.mw0 = reader.Double(*fapu, "mw0");
    try {
      f.Check();
    } catch (const OptionsError& e) {
      reader.Fail("/fapu", std::string("expected five positive distances: ") + e.what());
    }
    corpus.fapu = f;
  }
  if (Reader::Find(top, "fap_map")) {
    CorpusFapMap map;
    ReadFapMap(reader, reader.Group(top, "/", "fap_map"), corpus, map);
    corpus.fap_map = std::move(map);
  }

  const Object& utterances = reader.Group(top, "/", "utterances");
  // Links come sorted by name (the take ids); each group is opened only when it is read.
  for (const auto& [id, address] : reader.file().Links(utterances)) {
    const Object group = reader.file().Open(address, "/utterances/" + id);
    if (!group.is_group()) reader.Fail(group.path, "expected an utterance group");
    const std::string emotion = reader.String(group, "emotion");
    if (options.emotion && emotion != *options.emotion) continue;
    CorpusUtterance u;
    u.id = id;
    u.emotion = emotion;
    u.sentence_id = reader.String(group, "sentence_id");
    u.text = reader.String(group, "text");
    ReadUtterance(reader, group, corpus, options, u);
    corpus.utterances.push_back(std::move(u));
  }
  return corpus;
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
  if (!std::filesystem::is_regular_file(path)) throw IoError("cannot open corpus " + path.string() + ": no such file");
  Reader reader(h5read::FileBytes::Open(path.string()), path.string());
  return Read(reader, path, options);
}

Corpus ReadCorpusBytes(std::string_view bytes, const std::string& name, const CorpusReadOptions& options) {
  Reader reader(h5read::FileBytes::Memory(bytes.data(), bytes.size()), name);
  return Read(reader, name, options);
}

}  // namespace facecap::prep
