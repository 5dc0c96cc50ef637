// facecap options [prep|fill|train] [--markdown | --defaults]: the option tables (prep's, the gap
// filler's, the trainer's) as people read them: config name, flag, default, unit and range, help.
// --defaults prints a config file of the defaults, a starting point for --config FILE;
// --markdown the tables of docs/options.md.
#include <cstdio>
#include <string>

#include "apps/facecap/cli_common.h"
#include "core/option_table.h"
#include "prep/pipeline_options.h"
#include "training/train_option_table.h"

namespace facecap::cli {
namespace {

struct OptionsArgs {
  std::string command = "prep";
  bool markdown = false, defaults = false;
};

std::string Cell(std::string text) {
  for (std::size_t at = text.find('|'); at != std::string::npos; at = text.find('|', at + 2)) text.replace(at, 1, "\\|");
  return text;
}

template <typename Options>
void Print(const core::OptionTable<Options>& table, const OptionsArgs& args) {
  if (args.defaults) return PrintJson(table.Defaults());
  if (args.markdown) {
    std::printf("| config key | flag | default | unit; range | help |\n|---|---|---|---|---|\n");
    for (const auto& row : table.rows()) {
      const nlohmann::json value = table.DefaultOf(row);
      const std::string shown = value.is_null() ? "unset" : core::OptionSpec::FormatValue(value);
      std::printf("| `%s` | %s | %s | %s | %s |\n", row.name.c_str(),
                  row.flag.empty() ? "—" : ("`" + row.flag + "`").c_str(), shown.empty() ? "empty" : Cell(shown).c_str(),
                  Cell(row.RuleText()).c_str(), Cell(row.help).c_str());
    }
    return;
  }
  for (const auto& row : table.rows()) {
    const nlohmann::json value = table.DefaultOf(row);
    const std::string rule = row.RuleText();
    std::printf("%-40s %-26s default %s%s\n    %s\n", row.name.c_str(), row.flag.c_str(),
                value.is_null() ? "unset" : core::OptionSpec::FormatValue(value).c_str(),
                rule.empty() ? "" : ("  (" + rule + ")").c_str(), row.help.c_str());
  }
}

}  // namespace

void AddOptionsCommand(CLI::App& app) {
  auto* command = app.add_subcommand("options", "List the options of prep / export, fill or train: config keys, flags, "
                                                "defaults, ranges and help (docs/options.md)");
  auto args = std::make_shared<OptionsArgs>();
  command->add_option("COMMAND", args->command, "prep (also export), fill or train")
      ->capture_default_str()
      ->check(CLI::IsMember({"prep", "export", "fill", "train"}));
  auto* markdown = command->add_flag("--markdown", args->markdown, "As a Markdown table (docs/options.md)");
  command->add_flag("--defaults", args->defaults, "A config file (JSON) of every default, to edit for --config")
      ->excludes(markdown);
  command->callback([args] {
    if (args->command == "train") return Print(train::TrainOptionTable(), *args);
    if (args->command == "fill") return Print(prep::GapFillOptionTable(), *args);
    Print(prep::PrepOptionTable(), *args);
  });
}

}  // namespace facecap::cli
