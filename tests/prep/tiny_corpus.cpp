#include "tests/prep/tiny_corpus.h"

#include <hdf5.h>

#include <fstream>
#include <iterator>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/mpeg4/fap_table.h"
#include "core/speech/viseme_map.h"
#include "prep/corpus_export.h"

namespace facecap::test {

namespace {

// Phones, visemes and words covering [0, duration]: three stretches, silence at both ends.
core::Annotation Labels(double duration_s) {
  const double a = duration_s / 3, b = 2 * duration_s / 3;
  core::Annotation labels;
  labels.end_s = duration_s;
  auto tier = [&](const char* name, const char* first, const char* middle, const char* last) {
    core::LabelTier t;
    t.name = name;
    t.end_s = duration_s;
    t.intervals = {{0.0, a, first}, {a, b, middle}, {b, duration_s, last}};
    labels.tiers.push_back(std::move(t));
  };
  tier("phones", "", "m", "a");
  tier("visemes", "sil", "PBM", "A");
  tier("words", "", "ma", "");
  return labels;
}

}  // namespace

std::uintmax_t WriteTinyCorpus(const std::filesystem::path& path, const TinyCorpusOptions& options) {
  std::mt19937_64 rng(options.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  constexpr double kRate = 60.0;
  std::vector<std::string> names;
  for (int m = 0; m < options.markers; ++m) names.push_back("face" + std::to_string(m + 1));

  prep::SessionContext context;
  context.info.name = "tiny";
  context.visemes = core::VisemeMap::Default();
  if (options.fap_map) {
    context.fapu = core::Fapu{12.0, 65.0, 40.0, 30.0, 50.0};
    const auto n3 = static_cast<Eigen::Index>(3 * names.size());
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(38, n3);
    for (Eigen::Index r = 0; r < 38; ++r) m(r, r % n3) = 1.0;
    context.fap_map.emplace(names, m, Eigen::VectorXd::Constant(n3, 10.0), Eigen::VectorXd::Zero(38), *context.fapu,
                            "tiny");
  }

  std::vector<prep::PrepTake> takes(static_cast<std::size_t>(options.utterances));
  for (int i = 0; i < options.utterances; ++i) {
    prep::PrepTake& take = takes[static_cast<std::size_t>(i)];
    const char* emotion = i % 2 == 0 ? "neutral" : "happy";
    take.id = "s" + std::to_string(100 + i / 2) + "-" + emotion + "-1";
    take.info.emotion = emotion;
    take.info.sentence_id = "s" + std::to_string(100 + i / 2);
    take.info.text = "ma";
    take.info.rate_hz = kRate;
    core::Take head(names, options.frames, kRate);
    for (std::int64_t f = 0; f < options.frames; ++f)
      for (int m = 0; m < options.markers; ++m) {
        head.Position(f, m) = Eigen::Vector3f(static_cast<float>(noise(rng)), static_cast<float>(noise(rng)),
                                              static_cast<float>(10 + noise(rng)));
        head.flags(f, m) = core::kMeasured;
      }
    take.head = std::move(head);
    take.head_pose = Eigen::MatrixXd::Zero(options.frames, 12);
    for (std::int64_t f = 0; f < options.frames; ++f)
      take.head_pose(f, 0) = take.head_pose(f, 4) = take.head_pose(f, 8) = 1;
    take.faps.resize(options.frames, static_cast<Eigen::Index>(core::MarkerFapIds().size()));
    for (Eigen::Index r = 0; r < take.faps.rows(); ++r)
      for (Eigen::Index c = 0; c < take.faps.cols(); ++c) take.faps(r, c) = 100 * noise(rng);
    take.labels = Labels(static_cast<double>(options.frames) / kRate);
  }
  std::vector<const prep::PrepTake*> pointers;
  for (const auto& take : takes) pointers.push_back(&take);
  prep::ExportOptions export_options;
  export_options.test_sentences_per_emotion = 1;
  prep::WriteCorpusH5(path, context, pointers, export_options);
  return std::filesystem::file_size(path);
}

void DeclareRowsWithoutData(const std::filesystem::path& corpus, std::uint64_t rows) {
  const hid_t file = H5Fopen(corpus.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file < 0) throw std::runtime_error("cannot open " + corpus.string());
  const hid_t utterances = H5Gopen2(file, "utterances", H5P_DEFAULT);
  H5G_info_t info{};
  H5Gget_info(utterances, &info);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[256] = {};
    H5Lget_name_by_idx(utterances, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT);
    const hid_t group = H5Gopen2(utterances, name, H5P_DEFAULT);
    for (const char* dataset : {"faps", "markers", "head_pose", "flags"}) {
      const hid_t old_set = H5Dopen2(group, dataset, H5P_DEFAULT);
      const hid_t type = H5Dget_type(old_set);
      const hid_t old_space = H5Dget_space(old_set);
      hsize_t dims[3] = {};
      const int rank = H5Sget_simple_extent_dims(old_space, dims, nullptr);
      dims[0] = rows;
      H5Dclose(old_set);
      H5Sclose(old_space);
      H5Ldelete(group, dataset, H5P_DEFAULT);
      const hid_t space = H5Screate_simple(rank, dims, nullptr);
      H5Dclose(H5Dcreate2(group, dataset, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
      H5Sclose(space);
      H5Tclose(type);
    }
    H5Gclose(group);
  }
  H5Gclose(utterances);
  H5Fclose(file);
}

std::uint64_t DamageHeapStringSize(const std::filesystem::path& corpus, const std::string& text, std::uint64_t size) {
  std::string bytes;
  {
    std::ifstream in(corpus, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  // A global heap object is 2 bytes index, 2 reference count, 4 reserved, 8 size, then the data.
  const auto at = bytes.find(text);
  if (at == std::string::npos || at < 16)
    throw std::runtime_error("no heap string \"" + text + "\" in " + corpus.string());
  const std::uint64_t field = at - 8;
  std::uint64_t stored = 0;
  for (int b = 7; b >= 0; --b)
    stored = (stored << 8) | static_cast<unsigned char>(bytes[field + static_cast<std::uint64_t>(b)]);
  if (stored != text.size())
    throw std::runtime_error("\"" + text + "\" in " + corpus.string() + " is not a heap object");
  for (int b = 0; b < 8; ++b)
    bytes[field + static_cast<std::uint64_t>(b)] = static_cast<char>((size >> (8 * b)) & 0xFF);
  std::ofstream(corpus, std::ios::binary | std::ios::trunc) << bytes;
  return field;
}

}  // namespace facecap::test
