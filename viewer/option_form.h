#pragma once
// A form built from an option table (core/option_table.h): one tab per group of rows (a stage's
// options: "gap_fill", "filter", …; the struct's own rows under `own_tab`), a row per option with
// an editor for its kind (check box, spin box with the row's range, list of choices, or a line for
// numbers, names and lists), its default beside it and its help as the tooltip. The values are
// applied to an options struct through the same table, so a form sets exactly what a config file
// or a flag sets.
#include <map>
#include <set>
#include <string>
#include <vector>

#include <QWidget>
#include <nlohmann/json.hpp>

#include "core/option_table.h"

class QTabWidget;

namespace facecap::viewer {

class OptionForm : public QWidget {
  Q_OBJECT

 public:
  // A form over `table`'s rows except those in `skip` (options the panel sets its own way).
  template <typename Options>
  static OptionForm* For(const core::OptionTable<Options>& table, const std::set<std::string>& skip,
                         const QString& own_tab, QWidget* parent) {
    std::vector<core::OptionSpec> specs;
    nlohmann::json defaults = nlohmann::json::object();
    for (const auto& row : table.rows()) {
      if (skip.count(row.name)) continue;
      specs.push_back(row);
      defaults[row.name] = table.DefaultOf(row);
    }
    return new OptionForm(std::move(specs), std::move(defaults), own_tab, parent);
  }

  // `options` with every value of the form set through `table`. Throws OptionsError naming the
  // form, the option and what was expected for a value the row does not accept.
  template <typename Options>
  Options Apply(const core::OptionTable<Options>& table, Options options) const {
    for (const auto& [name, value] : Values()) {
      const auto* row = table.Find(name);
      if (row) table.Set(options, *row, value, "option " + name);
    }
    return options;
  }

  // Every option's value as the form holds it (by config name). Throws OptionsError for text the
  // row cannot read.
  std::map<std::string, nlohmann::json> Values() const;
  // Shows `value` in the editor of option `name` (a value of the row's kind).
  void SetValue(const std::string& name, const nlohmann::json& value);
  // The editor of option `name` (objectName "option:<name>"), nullptr when the form has none.
  QWidget* editor(const std::string& name) const;
  // The default shown beside option `name` ("1 s").
  QString default_text(const std::string& name) const;
  const std::vector<core::OptionSpec>& specs() const { return specs_; }
  QTabWidget* tabs() const { return tabs_; }

 private:
  OptionForm(std::vector<core::OptionSpec> specs, nlohmann::json defaults, const QString& own_tab, QWidget* parent);
  QWidget* MakeEditor(const core::OptionSpec& spec);

  std::vector<core::OptionSpec> specs_;
  nlohmann::json defaults_;
  std::map<std::string, QWidget*> editors_;
  std::map<std::string, QString> default_texts_;
  QTabWidget* tabs_;
};

}  // namespace facecap::viewer
