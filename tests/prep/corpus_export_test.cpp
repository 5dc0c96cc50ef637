// The corpus export: the deterministic split, the HDF5 file read back with the HDF5 C API (and with
// h5py when it is installed), .fap files through io::ReadFap, and the CSV views.
#include "prep/corpus_export.h"

#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io/fap_file.h"
#include "core/mpeg4/fap_table.h"
#include "prep/labels_stage.h"
#include "sim/simulator.h"
#include "tests/sim/sim_test_support.h"
#include "tests/test_support.h"

namespace facecap {
namespace {

namespace fs = std::filesystem;
using prep::ExportOptions;
using prep::PrepTake;
using prep::SessionContext;
using test::TempDir;

// ------------------------------------------------------------------------------------------------
// The split (takes without data: only ids and take.json matter)

std::vector<PrepTake> SplitTakes(int sentences, const std::vector<std::string>& emotions) {
  std::vector<PrepTake> takes;
  for (const auto& emotion : emotions)
    for (int s = 1; s <= sentences; ++s) {
      char sentence[8];
      std::snprintf(sentence, sizeof sentence, "s%03d", s);
      for (int n = 1; n <= (s == 3 ? 2 : 1); ++n) {  // sentence 3 recorded twice
        PrepTake take;
        take.id = std::string(sentence) + "-" + emotion + "-" + std::to_string(n);
        take.info.sentence_id = sentence;
        take.info.emotion = emotion;
        takes.push_back(std::move(take));
      }
    }
  return takes;
}

std::vector<const PrepTake*> Pointers(const std::vector<PrepTake>& takes) {
  std::vector<const PrepTake*> out;
  for (const auto& take : takes) out.push_back(&take);
  return out;
}

// emotion → test sentence ids
std::map<std::string, std::set<std::string>> TestSentences(const std::vector<PrepTake>& takes,
                                                           const std::map<std::string, std::string>& split) {
  std::map<std::string, std::set<std::string>> out;
  for (const auto& take : takes)
    if (split.at(take.id) == "test")
      out[take.info.emotion].insert(take.info.sentence_id);
  return out;
}

TEST(CorpusSplit, TenSentencesPerEmotionSameAcrossEmotionsAndSeeds) {
  const auto takes = SplitTakes(14, {"neutral", "happy", "angry"});
  ExportOptions options;
  const auto split = prep::AssignSplits(Pointers(takes), options);
  ASSERT_EQ(split.size(), takes.size());
  const auto test = TestSentences(takes, split);
  ASSERT_EQ(test.size(), 3u);
  for (const auto& [emotion, ids] : test) {
    EXPECT_EQ(ids.size(), 10u) << emotion;
    EXPECT_EQ(ids, test.at("neutral")) << "emotions with the same sentences hold out the same ones";
  }
  // Both takes of a sentence go to the same side.
  EXPECT_EQ(split.at("s003-happy-1"), split.at("s003-happy-2"));
  // Deterministic: the same seed gives the same split regardless of take order; another seed moves it.
  auto reversed = Pointers(takes);
  std::reverse(reversed.begin(), reversed.end());
  EXPECT_EQ(prep::AssignSplits(reversed, options), split);
  options.split_seed = 2;
  EXPECT_NE(TestSentences(takes, prep::AssignSplits(Pointers(takes), options)).at("happy"), test.at("happy"));
}

TEST(CorpusSplit, SmallEmotionsKeepATrainingSentence) {
  const auto takes = SplitTakes(5, {"sad"});
  ExportOptions options;
  const auto split = prep::AssignSplits(Pointers(takes), options);
  EXPECT_EQ(TestSentences(takes, split).at("sad").size(), 4u);
  options.test_sentences_per_emotion = 2;
  EXPECT_EQ(TestSentences(takes, prep::AssignSplits(Pointers(takes), options)).at("sad").size(), 2u);
  options.test_sentences_per_emotion = -1;
  EXPECT_THROW(options.Check(), OptionsError);
  // Without sentence/emotion keys the take id is parsed.
  PrepTake bare;
  bare.id = "s009-afraid-1";
  PrepTake other;
  other.id = "s010-afraid-1";
  options = {};
  options.test_sentences_per_emotion = 1;
  const auto bare_split = prep::AssignSplits({&bare, &other}, options);
  EXPECT_NE(bare_split.at(bare.id), bare_split.at(other.id));
}

// ------------------------------------------------------------------------------------------------
// The files, from a simulated session prepared from its truth

class CorpusExport : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const fs::path session = dir_->path() / "session";
    sim::Simulate(test::SmallSession(session, 3, {core::Emotion::kNeutral, core::Emotion::kSad}, test::Seed()));
    context_ = new SessionContext();
    context_->session_dir = session;
    context_->info = core::SessionInfo::Load(session / "session.json");
    context_->layout = core::MarkerLayout::Load(session / "layout.json");
    context_->visemes = core::VisemeMap::Default();
    const auto layout_json = test::ReadJson(session / "layout.json");
    const auto& f = layout_json["fapu"];
    context_->fapu = core::Fapu{f["irisd0_mm"], f["es0_mm"], f["ens0_mm"], f["mns0_mm"], f["mw0_mm"]};
    takes_ = new std::vector<PrepTake>();
    std::vector<std::string> ids;
    for (const auto& entry : fs::directory_iterator(session / "takes")) ids.push_back(entry.path().filename().string());
    std::sort(ids.begin(), ids.end());
    for (const auto& id : ids) takes_->push_back(Load(session, id));
  }
  static void TearDownTestSuite() {
    delete takes_;
    delete context_;
    delete dir_;
  }

  // A take as the earlier stages would leave it, built from the truth files.
  static PrepTake Load(const fs::path& session, const std::string& id) {
    PrepTake take;
    take.id = id;
    take.take_dir = session / "takes" / id;
    take.info = core::TakeInfo::Load(take.take_dir / "take.json");
    const fs::path truth = session / "truth" / id;
    const auto sync = test::ReadJson(truth / "sync.json");
    take.audio_offset_s = sync["offset_s"].get<double>();
    take.drift_ppm = sync["drift_ppm"].get<double>();
    take.audio_file = sync["audio_file"].get<std::string>();
    const auto markers = test::ReadCsv(truth / "markers_head.csv");
    const auto pose = test::ReadCsv(truth / "head_pose.csv");
    const auto faps = test::ReadCsv(truth / "faps.csv");
    std::vector<std::string> names;
    for (const auto& marker : context_->layout.markers) names.push_back(marker.name);
    const auto frames = markers.values.rows();
    core::Take head(names, frames, take.info.rate_hz);
    for (Eigen::Index r = 0; r < frames; ++r)
      for (Eigen::Index c = 0; c < 3 * static_cast<Eigen::Index>(names.size()); ++c)
        head.positions(r, c) = static_cast<float>(markers.values(r, c + 1));
    head.flags.setConstant(core::kMeasured);
    head.flags(0, 0) = 0;  // one missing sample, to see it in the file
    head.positions.row(0).head(3).setConstant(std::nanf(""));
    take.head = std::move(head);
    take.head_pose = pose.values.rightCols(12);
    take.faps = faps.values.rightCols(38);
    take.faps(1, 0) = std::nan("");
    prep::RunLabels(take, *context_, {});
    return take;
  }
  static std::vector<const PrepTake*> Takes() { return Pointers(*takes_); }

  static TempDir* dir_;
  static SessionContext* context_;
  static std::vector<PrepTake>* takes_;
};
TempDir* CorpusExport::dir_ = nullptr;
SessionContext* CorpusExport::context_ = nullptr;
std::vector<PrepTake>* CorpusExport::takes_ = nullptr;

// Small readers over the C API, enough to check what the exporter wrote.
struct H5 {
  hid_t id;
  herr_t (*close)(hid_t);
  ~H5() {
    if (id >= 0) close(id);
  }
};

std::vector<hsize_t> Shape(hid_t dataset) {
  H5 space{H5Dget_space(dataset), H5Sclose};
  std::vector<hsize_t> dims(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space.id)));
  H5Sget_simple_extent_dims(space.id, dims.data(), nullptr);
  return dims;
}

std::string StringAttr(hid_t owner, const char* name) {
  H5 attr{H5Aopen(owner, name, H5P_DEFAULT), H5Aclose};
  EXPECT_GE(attr.id, 0) << name;
  H5 type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type.id, H5T_VARIABLE);
  H5Tset_cset(type.id, H5T_CSET_UTF8);  // HDF5 does not convert between ASCII and UTF-8 strings
  char* value = nullptr;
  EXPECT_GE(H5Aread(attr.id, type.id, &value), 0) << name;
  std::string out = value ? value : "";
  H5free_memory(value);
  return out;
}

std::vector<std::string> StringsAttr(hid_t owner, const char* name) {
  H5 attr{H5Aopen(owner, name, H5P_DEFAULT), H5Aclose};
  H5 space{H5Aget_space(attr.id), H5Sclose};
  std::vector<char*> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id)));
  H5 type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(type.id, H5T_VARIABLE);
  H5Tset_cset(type.id, H5T_CSET_UTF8);  // HDF5 does not convert between ASCII and UTF-8 strings
  EXPECT_GE(H5Aread(attr.id, type.id, values.data()), 0) << name;
  std::vector<std::string> out;
  for (char* v : values) {
    out.emplace_back(v ? v : "");
    H5free_memory(v);
  }
  return out;
}

double DoubleAttr(hid_t owner, const char* name) {
  H5 attr{H5Aopen(owner, name, H5P_DEFAULT), H5Aclose};
  double value = NAN;
  EXPECT_GE(H5Aread(attr.id, H5T_NATIVE_DOUBLE, &value), 0) << name;
  return value;
}

std::vector<int> IntsAttr(hid_t owner, const char* name) {
  H5 attr{H5Aopen(owner, name, H5P_DEFAULT), H5Aclose};
  H5 space{H5Aget_space(attr.id), H5Sclose};
  std::vector<int> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id)));
  EXPECT_GE(H5Aread(attr.id, H5T_NATIVE_INT, values.data()), 0) << name;
  return values;
}

template <typename T>
std::vector<T> Read(hid_t group, const char* name, hid_t memory_type) {
  H5 set{H5Dopen2(group, name, H5P_DEFAULT), H5Dclose};
  H5 space{H5Dget_space(set.id), H5Sclose};
  std::vector<T> values(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id)));
  EXPECT_GE(H5Dread(set.id, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), 0) << name;
  return values;
}

struct Row {
  double start_s;
  double end_s;
  char* label;
};
std::vector<core::Interval> ReadSegments(hid_t group, const char* name) {
  H5 string_type{H5Tcopy(H5T_C_S1), H5Tclose};
  H5Tset_size(string_type.id, H5T_VARIABLE);
  H5Tset_cset(string_type.id, H5T_CSET_UTF8);
  H5 type{H5Tcreate(H5T_COMPOUND, sizeof(Row)), H5Tclose};
  H5Tinsert(type.id, "start_s", HOFFSET(Row, start_s), H5T_NATIVE_DOUBLE);
  H5Tinsert(type.id, "end_s", HOFFSET(Row, end_s), H5T_NATIVE_DOUBLE);
  H5Tinsert(type.id, "label", HOFFSET(Row, label), string_type.id);
  H5 set{H5Dopen2(group, name, H5P_DEFAULT), H5Dclose};
  H5 space{H5Dget_space(set.id), H5Sclose};
  std::vector<Row> rows(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id)));
  EXPECT_GE(H5Dread(set.id, type.id, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data()), 0) << name;
  std::vector<core::Interval> out;
  for (const auto& row : rows) out.push_back({row.start_s, row.end_s, row.label ? row.label : ""});
  H5Dvlen_reclaim(type.id, space.id, H5P_DEFAULT, rows.data());
  return out;
}

TEST_F(CorpusExport, Hdf5ReadsBackWithTheCApi) {
  TempDir out;
  const fs::path file = out / "corpus.h5";
  ExportOptions options;
  options.test_sentences_per_emotion = 1;
  prep::WriteCorpusH5(file, *context_, Takes(), options);
  // Only the finished file is left: the temporary was renamed.
  EXPECT_EQ(std::distance(fs::directory_iterator(out.path()), fs::directory_iterator()), 1);
  const auto splits = prep::AssignSplits(Takes(), options);

  H5 h5{H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose};
  ASSERT_GE(h5.id, 0);
  EXPECT_EQ(StringAttr(h5.id, "format"), "facecap-corpus");
  EXPECT_EQ(IntsAttr(h5.id, "version"), std::vector<int>{1});
  EXPECT_DOUBLE_EQ(DoubleAttr(h5.id, "fps"), 60.0);
  EXPECT_EQ(IntsAttr(h5.id, "fap_ids"), core::MarkerFapIds());
  const auto names = StringsAttr(h5.id, "marker_names");
  ASSERT_EQ(names.size(), context_->layout.markers.size());
  EXPECT_EQ(names.front(), context_->layout.markers.front().name);
  const auto classes = StringsAttr(h5.id, "viseme_classes");
  ASSERT_EQ(classes.size(), 25u);
  EXPECT_EQ(classes.front(), "sil");
  {
    H5 fapu{H5Gopen2(h5.id, "fapu", H5P_DEFAULT), H5Gclose};
    EXPECT_DOUBLE_EQ(DoubleAttr(fapu.id, "mw0"), context_->fapu->mw0);
    EXPECT_DOUBLE_EQ(DoubleAttr(fapu.id, "irisd0"), context_->fapu->irisd0);
  }
  int test_count = 0;
  for (const auto& take : *takes_) {
    SCOPED_TRACE(take.id);
    H5 group{H5Gopen2(h5.id, ("utterances/" + take.id).c_str(), H5P_DEFAULT), H5Gclose};
    ASSERT_GE(group.id, 0);
    const auto frames = static_cast<hsize_t>(take.faps.rows());
    const auto n = static_cast<hsize_t>(names.size());
    H5 faps{H5Dopen2(group.id, "faps", H5P_DEFAULT), H5Dclose};
    EXPECT_EQ(Shape(faps.id), (std::vector<hsize_t>{frames, 38}));
    H5 markers{H5Dopen2(group.id, "markers", H5P_DEFAULT), H5Dclose};
    EXPECT_EQ(Shape(markers.id), (std::vector<hsize_t>{frames, n, 3}));
    H5 pose{H5Dopen2(group.id, "head_pose", H5P_DEFAULT), H5Dclose};
    EXPECT_EQ(Shape(pose.id), (std::vector<hsize_t>{frames, 12}));
    H5 flags{H5Dopen2(group.id, "flags", H5P_DEFAULT), H5Dclose};
    EXPECT_EQ(Shape(flags.id), (std::vector<hsize_t>{frames, n}));

    const auto fap_values = Read<float>(group.id, "faps", H5T_NATIVE_FLOAT);
    EXPECT_TRUE(std::isnan(fap_values[38]));  // frame 1, fap3: missing stays NaN
    EXPECT_FLOAT_EQ(fap_values[5 * 38 + 7], static_cast<float>(take.faps(5, 7)));
    EXPECT_FLOAT_EQ(fap_values[(frames - 1) * 38 + 37], static_cast<float>(take.faps(take.faps.rows() - 1, 37)));
    const auto marker_values = Read<float>(group.id, "markers", H5T_NATIVE_FLOAT);
    EXPECT_TRUE(std::isnan(marker_values[0]));
    EXPECT_FLOAT_EQ(marker_values[(10 * n + 4) * 3 + 2], take.head->positions(10, 4 * 3 + 2));  // frame 10, marker 4, z
    const auto pose_values = Read<float>(group.id, "head_pose", H5T_NATIVE_FLOAT);
    EXPECT_FLOAT_EQ(pose_values[7 * 12 + 1], static_cast<float>(take.head_pose(7, 1)));    // r01
    EXPECT_FLOAT_EQ(pose_values[7 * 12 + 11], static_cast<float>(take.head_pose(7, 11)));  // tz
    const auto flag_values = Read<std::uint8_t>(group.id, "flags", H5T_NATIVE_UINT8);
    EXPECT_EQ(flag_values[0], 0);
    EXPECT_EQ(flag_values[1], core::kMeasured);

    for (const char* tier : {"phones", "visemes"}) {
      const auto segments = ReadSegments(group.id, tier);
      const auto& expected = take.labels.FindTier(tier)->intervals;
      ASSERT_EQ(segments.size(), expected.size()) << tier;
      for (std::size_t k = 0; k < segments.size(); ++k) {
        EXPECT_EQ(segments[k].start_s, expected[k].start_s);
        EXPECT_EQ(segments[k].end_s, expected[k].end_s);
        EXPECT_EQ(segments[k].label, expected[k].label);
      }
    }
    EXPECT_EQ(StringAttr(group.id, "emotion"), take.info.emotion);
    EXPECT_EQ(StringAttr(group.id, "sentence_id"), take.info.sentence_id);
    EXPECT_EQ(StringAttr(group.id, "text"), take.info.text);
    const std::string split = StringAttr(group.id, "split");
    EXPECT_EQ(split, splits.at(take.id));
    test_count += split == "test";
  }
  EXPECT_EQ(test_count, 2);  // one sentence per emotion, two emotions
}

TEST_F(CorpusExport, H5pyReadsTheFile) {
  // The first python3 on PATH may be a pyenv or venv interpreter without Debian's python3-h5py.
  std::string python;
  for (const char* candidate : {"python3", "/usr/bin/python3"})
    if (std::system((std::string(candidate) + " -c 'import h5py' > /dev/null 2>&1").c_str()) == 0) {
      python = candidate;
      break;
    }
  if (python.empty()) GTEST_SKIP() << "python3-h5py not installed (run.sh installs it); the C API test covers the file";
  TempDir out;
  const fs::path file = out / "corpus.h5";
  prep::WriteCorpusH5(file, *context_, Takes(), {});
  const std::string script =
      "import h5py,sys\n"
      "f=h5py.File(sys.argv[1],'r')\n"
      "s=lambda x: x if isinstance(x,str) else x.decode()\n"
      "print(s(f.attrs['format']),int(f.attrs['version']),float(f.attrs['fps']),len(f.attrs['fap_ids']),"
      "len(f.attrs['marker_names']),s(f.attrs['viseme_classes'][0]),'%.6f'%f['fapu'].attrs['mw0'])\n"
      "for k in sorted(f['utterances']):\n"
      " u=f['utterances'][k]\n"
      " print(k,u['faps'].shape,u['markers'].shape,u['head_pose'].shape,u['flags'].shape,u['phones'].shape[0],"
      "s(u['visemes'][0]['label']),s(u.attrs['emotion']),s(u.attrs['split']))\n";
  const fs::path py = out / "read.py";
  test::WriteText(py, script);
  FILE* pipe = popen((python + " " + py.string() + " " + file.string() + " 2>&1").c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[512];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  ASSERT_EQ(pclose(pipe), 0) << output;

  const auto splits = prep::AssignSplits(Takes(), {});
  char mw0[64];
  std::snprintf(mw0, sizeof mw0, "%.6f", context_->fapu->mw0);
  std::string expected = "facecap-corpus 1 60.0 38 " + std::to_string(context_->layout.markers.size()) + " sil " + mw0 + "\n";
  for (const auto& take : *takes_) {
    const auto t = std::to_string(take.faps.rows()), n = std::to_string(take.head->marker_count());
    expected += take.id + " (" + t + ", 38) (" + t + ", " + n + ", 3) (" + t + ", 12) (" + t + ", " + n + ") " +
                std::to_string(take.labels.FindTier("phones")->size()) + " " +
                take.labels.FindTier("visemes")->intervals.front().label + " " +
                take.info.emotion + " " + splits.at(take.id) + "\n";
  }
  EXPECT_EQ(output, expected);
}

TEST_F(CorpusExport, FapFilesAndCsvReadBack) {
  TempDir out;
  prep::WriteFapFiles(out / "fap", *context_, Takes(), {});
  prep::WriteCorpusCsv(out / "csv", *context_, Takes(), {});
  const auto ids = core::MarkerFapIds();
  for (const auto& take : *takes_) {
    SCOPED_TRACE(take.id);
    const core::FapSequence faps = io::ReadFap(out / "fap" / (take.id + ".fap"));
    ASSERT_EQ(faps.frame_count(), take.faps.rows());
    EXPECT_DOUBLE_EQ(faps.fps, 60.0);
    EXPECT_FALSE(faps.IsSent(1, ids[0]));  // the NaN
    for (std::int64_t f : {std::int64_t{0}, std::int64_t{17}, faps.frame_count() - 1})
      for (std::size_t k = 0; k < ids.size(); ++k) {
        if (f == 1 && k == 0) continue;
        ASSERT_TRUE(faps.IsSent(f, ids[k])) << f << " fap " << ids[k];
        EXPECT_DOUBLE_EQ(faps.Value(f, ids[k]), std::round(take.faps(f, static_cast<Eigen::Index>(k))));
      }
    const std::string csv = test::ReadText(out / "csv" / (take.id + ".csv"));
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), take.faps.rows() + 1);
    EXPECT_EQ(csv.substr(0, csv.find('\n')).substr(0, 23), "frame,time_s,fap3,fap4,");
    EXPECT_EQ(csv.substr(0, csv.find('\n')).substr(csv.find('\n') - 6), ",fap60");
  }
  const std::string index = test::ReadText(out / "csv" / "utterances.csv");
  EXPECT_EQ(index.substr(0, index.find('\n')), "id,emotion,sentence,split,frames");
  EXPECT_EQ(std::count(index.begin(), index.end(), '\n'), static_cast<long>(takes_->size() + 1));
  const auto& first = takes_->front();
  EXPECT_NE(index.find(first.id + "," + first.info.emotion + "," +
                       first.info.sentence_id + ","),
            std::string::npos);
}

TEST_F(CorpusExport, TakesThatAreNotReadyFailBeforeWriting) {
  TempDir out;
  const fs::path file = out / "corpus.h5";
  test::WriteText(file, "previous corpus");
  PrepTake unready = takes_->front();
  unready.faps.resize(0, 0);
  std::vector<const PrepTake*> takes = Takes();
  takes.push_back(&unready);
  try {
    prep::WriteCorpusH5(file, *context_, takes, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    // The first take is listed twice here; the error names it either way.
    EXPECT_NE(std::string(e.what()).find("take " + unready.id + ", export:"), std::string::npos) << e.what();
  }
  PrepTake no_labels = takes_->front();
  no_labels.id = "s099-neutral-1";
  no_labels.labels = {};
  try {
    prep::WriteCorpusH5(file, *context_, {&no_labels}, {});
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("labels stage"), std::string::npos) << e.what();
  }
  EXPECT_EQ(test::ReadText(file), "previous corpus");
  EXPECT_EQ(std::distance(fs::directory_iterator(out.path()), fs::directory_iterator()), 1);
}

}  // namespace
}  // namespace facecap
