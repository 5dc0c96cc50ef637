#include "viewer/option_form.h"

#include <climits>
#include <cmath>

#include <QCheckBox>
#include <QComboBox>
#include <QGridLayout>
#include <QLabel>
#include <QLineEdit>
#include <QScrollArea>
#include <QSpinBox>
#include <QTabWidget>
#include <QVBoxLayout>

namespace facecap::viewer {
namespace {

using core::OptionKind;
using core::OptionSpec;

QString ToQString(const std::string& text) { return QString::fromStdString(text); }

// "gap_fill.max_gap_s" → tab "gap_fill", label "max_gap_s"; own rows under `own_tab`.
std::pair<QString, QString> TabAndLabel(const std::string& name, const QString& own_tab) {
  const auto dot = name.find('.');
  if (dot == std::string::npos) return {own_tab, ToQString(name)};
  return {ToQString(name.substr(0, dot)), ToQString(name.substr(dot + 1))};
}

// The spin box limits of an integer row: its range, exclusive ends moved inwards.
std::pair<int, int> IntLimits(const OptionSpec& spec) {
  int low = INT_MIN, high = INT_MAX;
  if (spec.lower) low = static_cast<int>(std::ceil(spec.lower->value)) + (spec.lower->inclusive ? 0 : 1);
  if (spec.upper) high = static_cast<int>(std::floor(spec.upper->value)) - (spec.upper->inclusive ? 0 : 1);
  return {low, high};
}

}  // namespace

OptionForm::OptionForm(std::vector<OptionSpec> specs, nlohmann::json defaults, const QString& own_tab, QWidget* parent)
    : QWidget(parent), specs_(std::move(specs)), defaults_(std::move(defaults)) {
  setObjectName("option_form");
  tabs_ = new QTabWidget(this);
  tabs_->setObjectName("option_tabs");
  std::map<QString, QGridLayout*> grids;
  for (const OptionSpec& spec : specs_) {
    const auto [tab, label_text] = TabAndLabel(spec.name, own_tab);
    QGridLayout*& grid = grids[tab];
    if (!grid) {
      // Each tab scrolls: a stage with many options stays usable in a short panel.
      auto* scroll = new QScrollArea(tabs_);
      scroll->setWidgetResizable(true);
      auto* page = new QWidget(scroll);
      grid = new QGridLayout(page);
      grid->setColumnStretch(1, 1);
      scroll->setWidget(page);
      tabs_->addTab(scroll, tab);
    }
    const nlohmann::json& value = defaults_[spec.name];
    const std::string rule = spec.RuleText();
    QString default_text = value.is_null() ? QString("unset") : ToQString(OptionSpec::FormatValue(value));
    if (default_text.isEmpty()) default_text = "empty";
    if (!spec.unit.empty() && !value.is_null()) default_text += " " + ToQString(spec.unit);
    default_texts_[spec.name] = default_text;
    const QString tooltip = ToQString(spec.help) + (rule.empty() ? QString() : " (" + ToQString(rule) + ")") +
                            "\ndefault: " + default_text + "\nconfig key: " + ToQString(spec.name) +
                            (spec.flag.empty() ? QString() : ", flag: " + ToQString(spec.flag));
    auto* label = new QLabel(label_text + (spec.unit.empty() ? QString() : " (" + ToQString(spec.unit) + ")"), this);
    QWidget* editor = MakeEditor(spec);
    editor->setObjectName(ToQString("option:" + spec.name));
    auto* shown_default = new QLabel("default " + default_text, this);
    shown_default->setObjectName(ToQString("option_default:" + spec.name));
    shown_default->setEnabled(false);  // greyed: a hint, not a value
    for (QWidget* widget : {static_cast<QWidget*>(label), editor, static_cast<QWidget*>(shown_default)})
      widget->setToolTip(tooltip);
    const int row = grid->rowCount();
    grid->addWidget(label, row, 0);
    grid->addWidget(editor, row, 1);
    grid->addWidget(shown_default, row, 2);
    editors_[spec.name] = editor;
    SetValue(spec.name, value);
  }
  for (auto& [tab, grid] : grids) grid->setRowStretch(grid->rowCount(), 1);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addWidget(tabs_);
}

QWidget* OptionForm::MakeEditor(const OptionSpec& spec) {
  switch (spec.kind) {
    case OptionKind::kBool:
      return new QCheckBox(this);
    case OptionKind::kEnum: {
      auto* box = new QComboBox(this);
      for (const auto& choice : spec.choices) box->addItem(ToQString(choice));
      return box;
    }
    case OptionKind::kInt:
      if (!spec.nullable && !spec.wide) {
        auto* box = new QSpinBox(this);
        const auto [low, high] = IntLimits(spec);
        box->setRange(low, high);
        return box;
      }
      [[fallthrough]];
    default: {
      // Numbers as text: a spin box's fixed decimals cannot hold 1e-07 and 0.999 alike.
      auto* line = new QLineEdit(this);
      if (spec.kind == OptionKind::kList) line->setPlaceholderText("comma-separated; empty = none");
      if (spec.nullable) line->setPlaceholderText("empty = " + ToQString(spec.null_meaning.empty() ? "unset" : spec.null_meaning));
      return line;
    }
  }
}

void OptionForm::SetValue(const std::string& name, const nlohmann::json& value) {
  QWidget* widget = editor(name);
  if (!widget) return;
  if (auto* box = qobject_cast<QCheckBox*>(widget)) box->setChecked(value.is_boolean() && value.get<bool>());
  else if (auto* combo = qobject_cast<QComboBox*>(widget)) combo->setCurrentText(ToQString(OptionSpec::FormatValue(value)));
  else if (auto* spin = qobject_cast<QSpinBox*>(widget)) spin->setValue(value.is_number() ? value.get<int>() : 0);
  else if (auto* line = qobject_cast<QLineEdit*>(widget)) line->setText(ToQString(OptionSpec::FormatValue(value)));
}

std::map<std::string, nlohmann::json> OptionForm::Values() const {
  std::map<std::string, nlohmann::json> values;
  for (const OptionSpec& spec : specs_) {
    QWidget* widget = editor(spec.name);
    const std::string where = "option " + spec.name;
    if (auto* box = qobject_cast<QCheckBox*>(widget)) values[spec.name] = box->isChecked();
    else if (auto* combo = qobject_cast<QComboBox*>(widget)) values[spec.name] = combo->currentText().toStdString();
    else if (auto* spin = qobject_cast<QSpinBox*>(widget)) values[spec.name] = spin->value();
    else if (auto* line = qobject_cast<QLineEdit*>(widget)) values[spec.name] = spec.ParseText(line->text().toStdString(), where);
  }
  return values;
}

QWidget* OptionForm::editor(const std::string& name) const {
  const auto it = editors_.find(name);
  return it == editors_.end() ? nullptr : it->second;
}

QString OptionForm::default_text(const std::string& name) const {
  const auto it = default_texts_.find(name);
  return it == default_texts_.end() ? QString() : it->second;
}

}  // namespace facecap::viewer
