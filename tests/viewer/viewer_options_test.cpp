// The Prep panel's option form (issue 19): built from prep::PrepOptionTable(), a row per option
// with its default beside it and its help as tooltip, and values set in the form reach RunPrep
// (the report's and the take history's "options" are what the panel set).
#include <filesystem>

#include <gtest/gtest.h>
#include <QCheckBox>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QSpinBox>
#include <QTabWidget>
#include <QTest>

#include "core/take_info.h"
#include "prep/pipeline_options.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/background_job.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/option_form.h"
#include "viewer/prep_panel.h"
#include "viewer/studio_context.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

// The rows the panel sets its own way (stage boxes, "Selected takes only", the export format).
const std::set<std::string> kPanelOwn = {"stages", "take_ids", "export_h5", "export_fap", "export_csv"};

TEST(StudioOptions, ThePrepPanelShowsARowPerOptionWithItsDefaultAndHelp) {
  auto window = ShownWindow();
  window->ShowPanel("prep");
  PrepPanel* prep = window->prep();
  OptionForm* form = prep->options_form();
  ASSERT_TRUE(form);
  const auto& table = prep::PrepOptionTable();
  int rows = 0;
  for (const auto& row : table.rows()) {
    SCOPED_TRACE(row.name);
    QWidget* editor = form->editor(row.name);
    if (kPanelOwn.count(row.name)) {
      EXPECT_EQ(editor, nullptr);
      continue;
    }
    ++rows;
    ASSERT_TRUE(editor);
    EXPECT_EQ(editor->objectName().toStdString(), "option:" + row.name);
    EXPECT_TRUE(editor->toolTip().contains(QString::fromStdString(row.help))) << editor->toolTip().toStdString();
    // The default beside the editor is the struct's.
    const nlohmann::json value = table.DefaultOf(row);
    auto* shown = form->findChild<QLabel*>(QString::fromStdString("option_default:" + row.name));
    ASSERT_TRUE(shown);
    const std::string text = value.is_null() ? "unset" : core::OptionSpec::FormatValue(value);
    EXPECT_TRUE(shown->text().startsWith("default " + QString::fromStdString(text.empty() ? "empty" : text)))
        << shown->text().toStdString();
    // The editor starts at the default (the one documented exception: the studio's test sentences).
    const auto values = form->Values();
    if (row.name == "export.test_sentences_per_emotion")
      EXPECT_EQ(values.at(row.name), 1);
    else
      EXPECT_EQ(values.at(row.name), value);
  }
  EXPECT_EQ(rows, static_cast<int>(table.rows().size() - kPanelOwn.size()));
  EXPECT_EQ(static_cast<int>(form->specs().size()), rows);
  // A tab per stage and one for prep's own options.
  QStringList tabs;
  for (int i = 0; i < form->tabs()->count(); ++i) tabs << form->tabs()->tabText(i);
  EXPECT_EQ(tabs, QStringList({"prep", "identify", "marker_artefacts", "head_frame", "gap_fill", "filter", "sync", "labels", "faps", "export"}));
  // Editors follow the kind and the range: the filter order is a spin box limited to [1, 8].
  auto* order = qobject_cast<QSpinBox*>(form->editor("filter.order"));
  ASSERT_TRUE(order);
  EXPECT_EQ(order->minimum(), 1);
  EXPECT_EQ(order->maximum(), 8);
  auto* method = qobject_cast<QComboBox*>(form->editor("gap_fill.method"));
  ASSERT_TRUE(method);
  EXPECT_EQ(method->count(), 5);
  EXPECT_EQ(method->currentText(), "auto");
  SaveWindowShot(*window, "prep_options_form");
}

TEST(StudioOptions, ValuesSetInThePrepPanelReachRunPrep) {
  TempDir dir;
  const fs::path session = SimulateSession(dir / "session", 3, {Emotion::kNeutral}, 43);
  auto window = ShownWindow();
  ASSERT_TRUE(window->context()->OpenSession(session));
  window->ShowPanel("prep");
  PrepPanel* prep = window->prep();
  OptionForm* form = prep->options_form();
  // Typed into the editors as a user would.
  auto* max_gap = qobject_cast<QLineEdit*>(form->editor("gap_fill.max_gap_s"));
  ASSERT_TRUE(max_gap);
  max_gap->selectAll();
  QTest::keyClicks(max_gap, "0.4");
  auto* method = qobject_cast<QComboBox*>(form->editor("gap_fill.method"));
  method->setCurrentText("pchip");
  auto* order = qobject_cast<QSpinBox*>(form->editor("filter.order"));
  order->setValue(3);
  prep->truth_labels_box()->setChecked(true);

  bool ok = false;
  BackgroundJob* job = prep->Run();
  ASSERT_TRUE(job);
  ASSERT_TRUE(WaitForJob(job, &ok, 120000));
  ASSERT_TRUE(ok) << TakeRecentErrors().join("; ").toStdString();
  const nlohmann::json used = prep->last_report().options;
  EXPECT_EQ(used["gap_fill"]["max_gap_s"], 0.4);
  EXPECT_EQ(used["gap_fill"]["method"], "pchip");
  EXPECT_EQ(used["filter"]["order"], 3);
  EXPECT_EQ(used["labels"]["use_truth_transcription"], true);
  EXPECT_EQ(used["export"]["test_sentences_per_emotion"], 1);
  EXPECT_EQ(used["head_frame"]["bone_tolerance_mm"], 3.0);  // untouched: the default
  for (const auto& take : prep->last_report().takes) EXPECT_TRUE(take.ok) << take.id << ": " << take.error;
  // The take history holds the same values.
  const core::TakeInfo info = core::TakeInfo::Load(session / "takes" / "s001-neutral-1" / "take.json");
  ASSERT_FALSE(info.history.empty());
  EXPECT_EQ(info.history.back().details.at("options"), used);

  // Text a row cannot read is refused naming the option; nothing runs.
  max_gap->setText("soon");
  EXPECT_EQ(prep->Run(), nullptr);
  const QStringList errors = TakeRecentErrors();
  ASSERT_EQ(errors.size(), 1);
  EXPECT_TRUE(errors[0].contains("option gap_fill.max_gap_s: expected a number >= 0, got \"soon\""))
      << errors[0].toStdString();
}

}  // namespace
}  // namespace facecap::test
