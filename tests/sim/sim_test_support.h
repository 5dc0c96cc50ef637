#pragma once
// A small simulated session shared by the simulator tests, and readers for its truth files.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "sim/simulator.h"

namespace facecap::test {

// Numeric CSV with a header row: the header names and a rows × columns matrix; empty fields
// (missing values) read as NaN.
struct Csv {
  std::vector<std::string> header;
  Eigen::MatrixXd values;
};
Csv ReadCsv(const std::filesystem::path& path);
nlohmann::json ReadJson(const std::filesystem::path& path);

// Options for a quick session: `sentences` prompts × `emotions`, seeded.
sim::SimulationOptions SmallSession(const std::filesystem::path& out, int sentences,
                                    std::vector<core::Emotion> emotions, std::uint64_t seed);

}  // namespace facecap::test
