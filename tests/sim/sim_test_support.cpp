#include "tests/sim/sim_test_support.h"

#include <cmath>
#include <sstream>

#include "core/io/file_util.h"
#include "tests/test_support.h"

namespace facecap::test {

Csv ReadCsv(const std::filesystem::path& path) {
  const std::string text = ReadText(path);
  std::istringstream in(text);
  std::string line;
  Csv csv;
  std::getline(in, line);
  std::stringstream header(line);
  for (std::string cell; std::getline(header, cell, ',');) csv.header.push_back(cell);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream row(line);
    std::vector<double> values;
    for (std::string cell; std::getline(row, cell, ',');) {
      double value = std::nan("");  // empty field: missing value
      if (!cell.empty() && !io::ParseDouble(cell, value)) ADD_FAILURE() << path << ": not a number: " << cell;
      values.push_back(value);
    }
    if (line.back() == ',') values.push_back(std::nan(""));
    rows.push_back(std::move(values));
  }
  csv.values.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(csv.header.size()));
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (std::size_t c = 0; c < csv.header.size() && c < rows[r].size(); ++c)
      csv.values(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
  return csv;
}

nlohmann::json ReadJson(const std::filesystem::path& path) { return nlohmann::json::parse(ReadText(path)); }

sim::SimulationOptions SmallSession(const std::filesystem::path& out, int sentences,
                                    std::vector<core::Emotion> emotions, std::uint64_t seed) {
  sim::SimulationOptions options;
  options.out_dir = out;
  options.sentences = sentences;
  options.emotions = std::move(emotions);
  options.seed = seed;
  options.threads = 2;
  return options;
}

}  // namespace facecap::test
