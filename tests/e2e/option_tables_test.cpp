// The option tables (core/option_table.h) of prep, the gap filler and training: every row's default
// comes from its struct, and a value set by flag, by config file (dotted and nested keys) and
// read back from the JSON of the values used is the same value; config errors name the file, the
// key and what was expected; a flag overrides the config file; every row has help; every field of
// the options structs a user tunes has a row (a field added without one fails the field count);
// and each row's range is no looser than the struct's Check().
#include <cmath>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apps/facecap/option_flags.h"
#include "core/error.h"
#include "core/io/file_util.h"
#include "prep/pipeline_options.h"
#include "tests/test_support.h"
#include "training/train_option_table.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::OptionKind;

// The number of fields of an aggregate: the most initialisers `T{...}` takes.
struct AnyField {
  template <typename T>
  operator T() const;
};
template <typename T, typename... A>
constexpr int FieldCount() {
  if constexpr (requires { T{std::declval<A>()..., AnyField{}}; })
    return FieldCount<T, A..., AnyField>();
  else
    return sizeof...(A);
}

template <typename Options>
int RowsUnder(const core::OptionTable<Options>& table, const std::string& prefix) {
  int count = 0;
  for (const auto& row : table.rows()) {
    const bool nested = row.name.find('.') != std::string::npos;
    if (prefix.empty() ? !nested : row.name.rfind(prefix + ".", 0) == 0) ++count;
  }
  return count;
}

// Every field has a row, except those named here with the reason they are not a user's to tune.
TEST(OptionTables, EveryFieldOfTheOptionsStructsHasARow) {
  const auto& prep_table = prep::PrepOptionTable();
  // PrepOptions: its own fields plus one per nested stage struct.
  EXPECT_EQ(FieldCount<prep::PrepOptions>(), RowsUnder(prep_table, "") + 9)
      << "a PrepOptions field has no row in prep::PrepOptionTable()";
  EXPECT_EQ(FieldCount<prep::IdentifyOptions>(), RowsUnder(prep_table, "identify"));
  EXPECT_EQ(FieldCount<prep::MarkerArtefactOptions>(), RowsUnder(prep_table, "marker_artefacts"));
  EXPECT_EQ(FieldCount<prep::HeadFrameOptions>(), RowsUnder(prep_table, "head_frame"));
  // GapFillOptions::threads: prep fills on one thread per take, `facecap fill` on every core.
  EXPECT_EQ(FieldCount<prep::GapFillOptions>(), RowsUnder(prep_table, "gap_fill") + 1)
      << "a GapFillOptions field has no row in prep::GapFillOptionTable()";
  EXPECT_EQ(FieldCount<prep::GapFillOptions>(), static_cast<int>(prep::GapFillOptionTable().rows().size()) + 1);
  EXPECT_EQ(FieldCount<prep::FilterOptions>(), RowsUnder(prep_table, "filter"));
  EXPECT_EQ(FieldCount<prep::SyncOptions>(), RowsUnder(prep_table, "sync"));
  EXPECT_EQ(FieldCount<prep::LabelsOptions>(), RowsUnder(prep_table, "labels"));
  EXPECT_EQ(FieldCount<prep::FapOptions>(), RowsUnder(prep_table, "faps"));
  EXPECT_EQ(FieldCount<prep::ExportOptions>(), RowsUnder(prep_table, "export"));

  const auto& train_table = train::TrainOptionTable();
  EXPECT_EQ(FieldCount<train::TrainOptions>(), RowsUnder(train_table, "") + 2);
  EXPECT_EQ(FieldCount<train::PcaOptions>(), RowsUnder(train_table, "pca"));
  // FitOptions::threads: each fit is single-threaded so a model does not depend on the thread
  // count; FitOptions::per_utterance_blocks: Ceres' residual layout before the compressed block,
  // kept for bench_training's comparison, not a choice a user makes (the same iteration).
  EXPECT_EQ(FieldCount<train::FitOptions>(), RowsUnder(train_table, "fit") + 2);
}

template <typename Options>
void ExpectWellDescribed(const core::OptionTable<Options>& table) {
  std::set<std::string> names, flags;
  for (const auto& row : table.rows()) {
    SCOPED_TRACE(row.name);
    EXPECT_GE(row.help.size(), 10u) << "help too short";
    EXPECT_TRUE(names.insert(row.name).second) << "config name twice";
    if (!row.flag.empty()) {
      EXPECT_EQ(row.flag.rfind("--", 0), 0u);
      EXPECT_TRUE(flags.insert(row.flag).second) << "flag twice: " << row.flag;
    }
    // The default is the struct's, and it is a value the row accepts.
    const nlohmann::json value = table.DefaultOf(row);
    EXPECT_EQ(row.Violation(value), "") << value.dump();
    if (row.kind == OptionKind::kEnum) {
      EXPECT_GE(row.choices.size(), 2u);
    }
  }
}

TEST(OptionTables, EveryRowHasHelpAUniqueNameAndFlagAndAnAcceptedDefault) {
  ExpectWellDescribed(prep::PrepOptionTable());
  ExpectWellDescribed(prep::GapFillOptionTable());
  ExpectWellDescribed(train::TrainOptionTable());
  // Defaults read from the structs, spot-checked against the values the headers document.
  const nlohmann::json prep_defaults = prep::PrepOptionTable().Defaults();
  EXPECT_EQ(prep_defaults["gap_fill"]["max_gap_s"], 1.0);
  EXPECT_EQ(prep_defaults["head_frame"]["bone_tolerance_mm"], 3.0);
  EXPECT_EQ(prep_defaults["filter"]["cutoff_hz"], 12.0);
  EXPECT_EQ(prep_defaults["sync"]["mode"], "auto");
  EXPECT_EQ(prep_defaults["export"]["test_sentences_per_emotion"], 10);
  EXPECT_EQ(prep_defaults["stages"], nlohmann::json({"head", "gaps", "filter", "sync", "labels", "faps", "export"}));
  EXPECT_TRUE(prep_defaults["labels"]["fallback_class"].is_null());
  const nlohmann::json train_defaults = train::TrainOptionTable().Defaults();
  EXPECT_EQ(train_defaults["pca"]["components"], 10);
  EXPECT_TRUE(train_defaults["pca"]["variance"].is_null());
  EXPECT_EQ(train_defaults["fit"]["patience"], 8);
  EXPECT_EQ(train_defaults["frame_stride"], 2);
}

// A valid value other than the default, for any row.
nlohmann::json OtherValue(const core::OptionSpec& row, const nlohmann::json& value) {
  switch (row.kind) {
    case OptionKind::kBool: return !value.get<bool>();
    case OptionKind::kString: return "other value";
    case OptionKind::kEnum:
      for (const auto& choice : row.choices)
        if (choice != value) return choice;
      return value;
    case OptionKind::kList:
      if (!row.choices.empty()) return nlohmann::json{row.choices[1], row.choices[2]};  // stages: gaps, filter? any two
      return nlohmann::json{"First", "Second"};
    case OptionKind::kInt: {
      const std::int64_t v = value.is_null() ? 1 : value.get<std::int64_t>();
      const std::int64_t up = v + 1;
      if (!row.upper || up <= row.upper->value) return up;
      return v - 1;
    }
    case OptionKind::kDouble: {
      const double lo = row.lower ? row.lower->value : 0.0;
      if (value.is_null()) return row.upper ? (lo + row.upper->value) / 2 : lo + 1.0;
      const double v = value.get<double>();
      if (row.upper) return v < row.upper->value ? (v + row.upper->value) / 2 : (v + lo) / 2;
      return v * 1.5 + 0.25;
    }
  }
  return value;
}

// How `value` is written on a command line for `row`.
std::vector<std::string> FlagArgs(const core::OptionSpec& row, const nlohmann::json& value) {
  if (row.kind == OptionKind::kBool) return {value.get<bool>() ? row.flag : "--no-" + row.flag.substr(2)};
  return {row.flag, core::OptionSpec::FormatValue(value)};
}

template <typename Options>
Options ParseFlags(const core::OptionTable<Options>& table, std::vector<std::string> args,
                   const fs::path& config = {}) {
  CLI::App app("test");
  cli::OptionFlags flags;
  flags.Add(&app, table, "options");
  flags.AddConfig(&app, "test");
  if (!config.empty()) {
    args.push_back("--config");
    args.push_back(config.string());
  }
  std::vector<const char*> argv = {"test"};
  for (const auto& arg : args) argv.push_back(arg.c_str());
  app.parse(static_cast<int>(argv.size()), argv.data());
  return flags.Resolve(table, Options{});
}

void WriteText(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

template <typename Options>
void ExpectRoundTrips(const core::OptionTable<Options>& table, const TempDir& dir) {
  int flagged = 0;
  for (const auto& row : table.rows()) {
    SCOPED_TRACE(row.name);
    const nlohmann::json defaults = table.Defaults();
    const nlohmann::json value = OtherValue(row, table.DefaultOf(row));
    ASSERT_NE(value, table.DefaultOf(row));
    ASSERT_EQ(row.Violation(value), "");
    // Through the config file, dotted and nested.
    const fs::path dotted = dir.path() / "dotted.json", nested = dir.path() / "nested.json";
    WriteText(dotted, nlohmann::json{{row.name, value}}.dump());
    nlohmann::json nested_json;
    nlohmann::json* node = &nested_json;
    for (const auto& part : core::option_detail::SplitName(row.name)) node = &(*node)[part];
    *node = value;
    WriteText(nested, nested_json.dump());
    for (const fs::path& file : {dotted, nested}) {
      Options options;
      table.ApplyFile(file, options);
      EXPECT_EQ(row.get(options), value) << file.filename();
      // Every other row keeps its default.
      nlohmann::json expected = defaults;
      nlohmann::json* at = &expected;
      for (const auto& part : core::option_detail::SplitName(row.name)) at = &(*at)[part];
      *at = value;
      EXPECT_EQ(table.ToJson(options), expected);
      // JSON of the values used, read back into a default struct: the same values.
      Options back;
      table.Apply(table.ToJson(options), back, "values used");
      EXPECT_EQ(table.ToJson(back), table.ToJson(options));
    }
    // Through its flag, as typed on a command line.
    if (!row.flag.empty()) {
      ++flagged;
      const Options options = ParseFlags(table, FlagArgs(row, value));
      EXPECT_EQ(row.get(options), value);
    }
  }
  EXPECT_GT(flagged, 0);
}

TEST(OptionTables, EveryOptionRoundTripsThroughFlagConfigAndJson) {
  TempDir dir;
  ExpectRoundTrips(prep::PrepOptionTable(), dir);
  ExpectRoundTrips(prep::GapFillOptionTable(), dir);
  ExpectRoundTrips(train::TrainOptionTable(), dir);
}

TEST(OptionTables, ConfigErrorsNameTheFileTheKeyAndWhatWasExpected) {
  TempDir dir;
  const auto& table = prep::PrepOptionTable();
  auto error_of = [&](const std::string& text) -> std::string {
    const fs::path file = dir.path() / "prep.json";
    WriteText(file, text);
    prep::PrepOptions options;
    try {
      table.ApplyFile(file, options);
    } catch (const Error& error) {  // OptionsError, or the JSON reader's FormatError
      return error.what();
    }
    return "no error";
  };
  const std::string file = (dir.path() / "prep.json").string();
  EXPECT_EQ(error_of(R"({"gap_fill": {"max_gap": 2}})"),
            file + ": unknown key \"gap_fill.max_gap\" (did you mean \"gap_fill.max_gap_s\"?); docs/options.md lists the keys");
  EXPECT_EQ(error_of(R"({"bone_tolerance_mm": 2})"),
            file + ": unknown key \"bone_tolerance_mm\" (did you mean \"head_frame.bone_tolerance_mm\"?); docs/options.md "
                   "lists the keys");
  EXPECT_EQ(error_of(R"({"gap_fill.max_gap_s": "long"})"),
            file + ": key gap_fill.max_gap_s: expected a number >= 0, got \"long\"");
  EXPECT_EQ(error_of(R"({"filter": {"order": 2.5}})"), file + ": key filter.order: expected an integer in [1, 8], got 2.5");
  EXPECT_EQ(error_of(R"({"filter": {"order": 9}})"), file + ": key filter.order: expected an integer in [1, 8], got 9");
  EXPECT_EQ(error_of(R"({"sync": {"max_jitter_ms": 0}})"), file + ": key sync.max_jitter_ms: expected a number > 0, got 0");
  EXPECT_EQ(error_of(R"({"sync": {"mode": "radio"}})"),
            file + ": key sync.mode: expected one of auto, pulses, start-stop, ltc, got \"radio\"");
  EXPECT_EQ(error_of(R"({"unlabelled": 1})"), file + ": key unlabelled: expected true or false, got 1");
  EXPECT_EQ(error_of(R"({"stages": ["head", "lunch"]})"),
            file + ": key stages: expected a list of identify, head, gaps, filter, sync, labels, faps, export, all, got "
                   "[\"head\",\"lunch\"]");
  EXPECT_EQ(error_of(R"({"labels": {"fallback_class": 3}})"),
            file + ": key labels.fallback_class: expected a string (or null: unknown phones fail the take), got 3");
  EXPECT_EQ(error_of("[1, 2]"), file + ": expected a JSON object of option names and values (docs/options.md), got array");
  // Not JSON at all: the JSON reader's error, at the byte, naming the file.
  const std::string broken = error_of("{\"filter\": ");
  EXPECT_NE(broken.find(file), std::string::npos) << broken;
}

TEST(OptionTables, AFlagOverridesTheConfigFileWhateverTheOrder) {
  TempDir dir;
  const fs::path config = dir.path() / "prep.json";
  WriteText(config, R"({"gap_fill": {"max_gap_s": 2.5, "method": "pca"}, "filter.cutoff_hz": 8})");
  const auto& table = prep::PrepOptionTable();
  const prep::PrepOptions options = ParseFlags(table, {"--max-gap", "0.75"}, config);
  EXPECT_EQ(options.gap_fill.max_gap_s, 0.75);               // the flag
  EXPECT_EQ(options.gap_fill.method, prep::GapFillOptions::Method::kPca);  // the file
  EXPECT_EQ(options.filter.cutoff_hz, 8.0);                  // the file
  EXPECT_EQ(options.head_frame.bone_tolerance_mm, 3.0);      // the default
  // --config first on the command line: still the flag.
  CLI::App app("test");
  cli::OptionFlags flags;
  flags.Add(&app, table, "options");
  flags.AddConfig(&app, "test");
  const std::string config_text = config.string();
  const char* argv[] = {"test", "--config", config_text.c_str(), "--cutoff", "6"};
  app.parse(5, argv);
  EXPECT_EQ(flags.Resolve(table, prep::PrepOptions{}).filter.cutoff_hz, 6.0);
}

TEST(OptionTables, FlagErrorsNameTheFlag) {
  const auto& table = prep::PrepOptionTable();
  auto error_of = [&](std::vector<std::string> args) -> std::string {
    try {
      ParseFlags(table, std::move(args));
    } catch (const OptionsError& error) {
      return error.what();
    }
    return "no error";
  };
  EXPECT_EQ(error_of({"--max-gap", "soon"}), "--max-gap (gap_fill.max_gap_s): expected a number >= 0, got \"soon\"");
  EXPECT_EQ(error_of({"--bone-tolerance", "-2"}),
            "--bone-tolerance (head_frame.bone_tolerance_mm): expected a number > 0, got \"-2\"");
  // A rule between fields is Check()'s, and its message is prefixed with the flag of the field.
  EXPECT_EQ(error_of({"--max-gap", "0.01"}), "--max-gap: gap_fill.max_gap_s = 0.01 must be >= pchip_max_gap_s");
  EXPECT_EQ(error_of({"--takes", "a,a"}), "--takes: prep.take_ids = a is named twice");
  // The field the message starts with, not one its rule names.
  const auto& gap_fill = prep::GapFillOptionTable();
  EXPECT_EQ(cli::OptionFlags::NameFlag(gap_fill, "gap_fill.max_gap_s = 1 must be >= pchip_max_gap_s"),
            "--max-gap: gap_fill.max_gap_s = 1 must be >= pchip_max_gap_s");
  EXPECT_EQ(cli::OptionFlags::NameFlag(gap_fill, "gap_fill.pchip_max_gap_s = -1 must be >= 0"),
            "--pchip-max-gap: gap_fill.pchip_max_gap_s = -1 must be >= 0");
  EXPECT_EQ(cli::OptionFlags::NameFlag(table, "prep.threads = -1 must be >= 0"), "--threads: prep.threads = -1 must be >= 0");
  EXPECT_EQ(cli::OptionFlags::NameFlag(table, "something else"), "something else");
}

// A value just outside a row's range is one the struct's Check() refuses too: the row never
// promises more than the struct keeps.
template <typename Options>
void ExpectRangesNoLooserThanCheck(const core::OptionTable<Options>& table) {
  for (const auto& row : table.rows()) {
    if (row.kind != OptionKind::kInt && row.kind != OptionKind::kDouble) continue;
    SCOPED_TRACE(row.name);
    const double step = row.kind == OptionKind::kInt ? 1.0 : 1e-6;
    std::vector<double> outside;
    if (row.lower) outside.push_back(row.lower->inclusive ? row.lower->value - step : row.lower->value);
    if (row.upper) outside.push_back(row.upper->inclusive ? row.upper->value + step : row.upper->value);
    for (const double v : outside) {
      Options options;
      const nlohmann::json value = row.kind == OptionKind::kInt ? nlohmann::json(static_cast<std::int64_t>(v)) : nlohmann::json(v);
      if (v < 0 && row.wide) continue;  // an unsigned field cannot hold it
      row.set(options, value);
      EXPECT_THROW(options.Check(), OptionsError) << v;
    }
  }
}

TEST(OptionTables, RangesAreNoLooserThanTheStructsCheck) {
  ExpectRangesNoLooserThanCheck(prep::PrepOptionTable());
  ExpectRangesNoLooserThanCheck(train::TrainOptionTable());
}

// docs/options.md (made by `facecap options … --markdown`) lists every row with its flag.
TEST(OptionTables, DocsOptionsListsEveryRow) {
  const std::string doc = io::ReadFileBytes(fs::path(FACECAP_SOURCE_DIR) / "docs" / "options.md");
  auto expect_listed = [&](const auto& table) {
    for (const auto& row : table.rows()) {
      const std::string flag = row.flag.empty() ? "—" : "`" + row.flag + "`";
      EXPECT_NE(doc.find("| `" + row.name + "` | " + flag + " |"), std::string::npos)
          << row.name << " is not in docs/options.md: regenerate it with facecap options --markdown";
    }
  };
  expect_listed(prep::PrepOptionTable());
  expect_listed(prep::GapFillOptionTable());
  expect_listed(train::TrainOptionTable());
}

}  // namespace
}  // namespace facecap::test
