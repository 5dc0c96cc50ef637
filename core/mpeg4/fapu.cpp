#include "core/mpeg4/fapu.h"

#include <cmath>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/file_util.h"
#include "core/io/json_text.h"
#include "core/options.h"

namespace facecap::core {

double Fapu::UnitMm(FapUnit unit) const {
  switch (unit) {
    case FapUnit::kMNS: return mns0 / 1024.0;
    case FapUnit::kMW: return mw0 / 1024.0;
    case FapUnit::kENS: return ens0 / 1024.0;
    case FapUnit::kES: return es0 / 1024.0;
    case FapUnit::kIRISD: return irisd0 / 1024.0;
    case FapUnit::kAU: return 1e-5;
  }
  return 0.0;
}

void Fapu::Check() const {
  auto positive = [](double value) { return std::isfinite(value) && value > 0.0; };
  CheckOption(positive(irisd0), "Fapu", "irisd0", irisd0, "must be finite and > 0 (mm)");
  CheckOption(positive(es0), "Fapu", "es0", es0, "must be finite and > 0 (mm)");
  CheckOption(positive(ens0), "Fapu", "ens0", ens0, "must be finite and > 0 (mm)");
  CheckOption(positive(mns0), "Fapu", "mns0", mns0, "must be finite and > 0 (mm)");
  CheckOption(positive(mw0), "Fapu", "mw0", mw0, "must be finite and > 0 (mm)");
}

namespace {

// The rules' constants (documented in fapu.h).
constexpr double kEyeLineFraction = 0.4;
constexpr double kIrisOverEyeSeparation = 0.18;

Eigen::Vector3d Neutral(const MarkerLayout& layout, const std::string& feature_point,
                        const char* needed_for) {
  const int index = layout.FindFeaturePoint(feature_point);
  const std::string where = "marker layout \"" + layout.name + "\"";
  if (index < 0)
    throw Error(where + " has no marker on MPEG-4 feature point " + feature_point + ", needed to estimate " +
                needed_for + "; add that marker or give measured FAPU in the layout's \"fapu\" object");
  const auto& marker = layout.markers[static_cast<std::size_t>(index)];
  if (!marker.neutral_mm)
    throw Error(where + ": marker \"" + marker.name + "\" (feature point " + feature_point +
                ") has no neutral_mm, needed to estimate " + needed_for);
  return *marker.neutral_mm;
}

}  // namespace

Fapu EstimateFapu(const MarkerLayout& layout) {
  Fapu fapu;
  fapu.mw0 = Neutral(layout, "8.3", "MW0").x() - Neutral(layout, "8.4", "MW0").x();

  const double nose_base_y = 0.5 * (Neutral(layout, "9.1", "ENS0 and MNS0").y() +
                                    Neutral(layout, "9.2", "ENS0 and MNS0").y());
  const double inner_upper_lip_y = 0.5 * (Neutral(layout, "8.1", "MNS0").y() + Neutral(layout, "8.2", "MNS0").y());
  fapu.mns0 = nose_base_y - inner_upper_lip_y;

  const double brow_top_y = 0.5 * (Neutral(layout, "4.3", "ENS0").y() + Neutral(layout, "4.4", "ENS0").y());
  const double pupil_y = brow_top_y - kEyeLineFraction * (brow_top_y - nose_base_y);
  fapu.ens0 = pupil_y - nose_base_y;

  const double left_pupil_x = 0.5 * (Neutral(layout, "4.1", "ES0").x() + Neutral(layout, "4.5", "ES0").x());
  const double right_pupil_x = 0.5 * (Neutral(layout, "4.2", "ES0").x() + Neutral(layout, "4.6", "ES0").x());
  fapu.es0 = left_pupil_x - right_pupil_x;
  fapu.irisd0 = kIrisOverEyeSeparation * fapu.es0;

  try {
    fapu.Check();
  } catch (const OptionsError& error) {
    throw Error("FAPU estimated from marker layout \"" + layout.name + "\" are not all positive (" +
                error.what() + "); check that neutral_mm uses the MPEG-4 head frame (+x the face's left, +y up)");
  }
  return fapu;
}

std::optional<Fapu> FapuFromLayoutJson(const std::string& text, const std::string& source_name) {
  const nlohmann::json json = io::ParseJson(text, source_name);
  if (!json.is_object() || !json.contains("fapu")) return std::nullopt;
  const auto& object = json["fapu"];
  if (!object.is_object()) throw FormatError(source_name, {}, "\"fapu\" to be an object of *_mm numbers");
  auto read = [&](const char* key) {
    if (!object.contains(key) || !object[key].is_number())
      throw FormatError(source_name, {}, std::string("fapu.") + key + " to be a number (mm)");
    const double value = object[key].get<double>();
    if (!std::isfinite(value) || value <= 0.0)
      throw FormatError(source_name, {}, std::string("fapu.") + key + " to be > 0 (mm), got " + std::to_string(value));
    return value;
  };
  Fapu fapu;
  fapu.irisd0 = read("irisd0_mm");
  fapu.es0 = read("es0_mm");
  fapu.ens0 = read("ens0_mm");
  fapu.mns0 = read("mns0_mm");
  fapu.mw0 = read("mw0_mm");
  return fapu;
}

namespace {

// Through ReadFileBytes: a FIFO or device is refused by name instead of blocking the reader.
std::string ReadFile(const std::filesystem::path& path) { return io::ReadFileBytes(path); }

}  // namespace

std::optional<Fapu> FapuFromLayoutFile(const std::filesystem::path& path) {
  return FapuFromLayoutJson(ReadFile(path), path.string());
}

Fapu FapuForLayoutFile(const std::filesystem::path& path) {
  const std::string text = ReadFile(path);
  if (auto measured = FapuFromLayoutJson(text, path.string())) return *measured;
  return EstimateFapu(MarkerLayout::FromJsonText(text, path.string()));
}

std::string FapuToJson(const Fapu& fapu) {
  const nlohmann::json json{{"irisd0_mm", fapu.irisd0}, {"es0_mm", fapu.es0}, {"ens0_mm", fapu.ens0},
                            {"mns0_mm", fapu.mns0}, {"mw0_mm", fapu.mw0}};
  return json.dump();
}

}  // namespace facecap::core
