#pragma once
// An option table (core/option_table.h) as CLI11 flags of one command, with `--config FILE`.
// Each row with a flag becomes an option whose help shows its unit, range and default (read from
// the default-constructed struct). The texts given are kept and applied after parsing, so the
// order is fixed whatever the order on the command line: the command's starting options, then the
// config file, then the flags (a flag given overrides the file), then the struct's Check(), whose
// errors are prefixed with the flag that sets the field they name ("--max-gap: gap_fill.max_gap_s
// = -1 must be >= 0").
#include <map>
#include <set>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/error.h"
#include "core/option_table.h"

namespace facecap::cli {

class OptionFlags {
 public:
  // Adds a flag per row of `table` that has one (except the rows named in `skip`), in `group`.
  template <typename Options>
  void Add(CLI::App* command, const core::OptionTable<Options>& table, const std::string& group,
           const std::set<std::string>& skip = {}) {
    const Options defaults{};
    for (const auto& row : table.rows()) {
      if (row.flag.empty() || skip.count(row.name)) continue;
      const std::string name = row.name;
      const nlohmann::json default_value = row.get(defaults);
      std::string help = row.help;
      const std::string rule = row.RuleText();
      if (!rule.empty()) help += " (" + rule + ")";
      help += "; config key " + name;
      CLI::Option* option = nullptr;
      if (row.kind == core::OptionKind::kBool) {
        // A flag sets true; one whose default is true also gets --no-<flag>.
        const bool on_by_default = default_value.is_boolean() && default_value.get<bool>();
        const std::string names = on_by_default ? row.flag + ",!--no-" + row.flag.substr(2) : row.flag;
        option = command->add_flag_function(
            names, [this, name](std::int64_t count) { texts_[name] = count > 0 ? "true" : "false"; }, help);
        if (on_by_default) help += " (default on)";
        option->description(help);
      } else if (row.kind == core::OptionKind::kList) {
        option = command->add_option_function<std::vector<std::string>>(
            row.flag,
            [this, name](const std::vector<std::string>& items) {
              std::string joined;
              for (const auto& item : items) joined += (joined.empty() ? "" : ",") + item;
              texts_[name] = joined;
            },
            help);
        // One comma-separated argument per occurrence (repeats add up), so a positional after
        // the list is not taken for an item.
        option->delimiter(',')->allow_extra_args(false);
        option->default_str(core::OptionSpec::FormatValue(default_value));
      } else {
        option = command->add_option_function<std::string>(
            row.flag, [this, name](const std::string& text) { texts_[name] = text; }, help);
        option->default_str(core::OptionSpec::FormatValue(default_value));
        option->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
      }
      option->group(group);
      if (row.kind != core::OptionKind::kBool) option->type_name(TypeName(row.kind));
      flags_[name] = row.flag;
    }
  }

  // `--config FILE`: a JSON object of the same names, nested or dotted (docs/options.md).
  void AddConfig(CLI::App* command, const std::string& what);

  // The options: `options` (the command's start), the config file's values, the flags given, in
  // that order; then options.Check(). Errors name the file and key, or the flag.
  template <typename Options>
  Options Resolve(const core::OptionTable<Options>& table, Options options) const {
    if (!config_.empty()) table.ApplyFile(config_, options);
    for (const auto& row : table.rows()) {
      const auto text = texts_.find(row.name);
      if (text == texts_.end()) continue;
      const std::string where = flags_.at(row.name) + " (" + row.name + ")";
      table.Set(options, row, row.ParseText(text->second, where), where);
    }
    CheckNamingFlags(table, options);
    return options;
  }

  // Whether the row `name` was given as a flag.
  bool Given(const std::string& name) const { return texts_.count(name) > 0; }
  const std::string& config_file() const { return config_; }

  // options.Check(), an OptionsError prefixed with the flag of the row it names.
  template <typename Options>
  static void CheckNamingFlags(const core::OptionTable<Options>& table, const Options& options) {
    try {
      options.Check();
    } catch (const OptionsError& error) {
      throw OptionsError(NameFlag(table, error.what()));
    }
  }
  // "<flag>: <message>" for the row `message` names (when it has a flag), else `message`.
  template <typename Options>
  static std::string NameFlag(const core::OptionTable<Options>& table, const std::string& message) {
    const auto* row = table.RowNamedIn(message);
    return row && !row->flag.empty() ? row->flag + ": " + message : message;
  }

 private:
  static const char* TypeName(core::OptionKind kind);

  std::map<std::string, std::string> texts_;  // row name → the text given (the last one)
  std::map<std::string, std::string> flags_;  // row name → its flag
  std::string config_;
};

}  // namespace facecap::cli
