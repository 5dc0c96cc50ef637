// The studio's gap manager (issues 19 and 21) driven through its widgets on a simulated take
// without tracker gaps, into which gaps are cut at known places: a 5-frame, a 30-frame and a
// 90-frame (1.5 s at 60 Hz) gap inside the take and one at its end. The table lists exactly those,
// sorts by length, and a row moves the cursor; "Fill all" up to 1 s fills the first two with the
// values, methods and validation errors prep's RunGapFill gives on the same take and options,
// leaves the other two with their reasons, and is one undo that restores every sample bit for
// bit; per-gap plans with chosen donors (rigid from 3, pattern from 1) give what prep gives with
// those donors.
#include <cmath>
#include <cstring>
#include <filesystem>

#include <gtest/gtest.h>
#include <QApplication>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QHeaderView>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QSortFilterProxyModel>
#include <QSpinBox>
#include <QSplitter>
#include <QStatusBar>
#include <QTableView>
#include <QTest>
#include <QUndoStack>

#include "core/io/registry.h"
#include "prep/gap_fill.h"
#include "sim/simulator.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/background_job.h"
#include "viewer/cleaning_ops.h"
#include "viewer/cleaning_panel.h"
#include "viewer/gap_manager.h"
#include "viewer/main_window.h"
#include "viewer/studio_context.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;
using Method = prep::GapFillOptions::Method;

struct Cut {
  const char* marker;
  std::int64_t first, frames;  // frames < 0: the last -frames frames of the take
};
constexpr Cut kCuts[] = {{"LowerLipMid", 40, 5}, {"Chin", 60, 30}, {"UpperLipMid", 50, 90}, {"NoseTip", 0, -20}};

// A one-sentence session whose tracker leaves no gaps, with kCuts cut into its take's markers.c3d.
fs::path GapSession(const fs::path& out, std::uint64_t salt) {
  sim::SimulationOptions options;
  options.out_dir = out;
  options.sentences = 1;
  options.emotions = {Emotion::kNeutral};
  options.seed = Seed() + salt;
  options.threads = 2;
  options.tracker.gaps = sim::GapLevel::kNone;
  options.tracker.drop_fraction = 0.0;
  sim::Simulate(options);
  const fs::path file = out / "takes" / FirstTake(out) / "markers.c3d";
  core::Take take = io::ReadTake(file);
  for (const Cut& cut : kCuts) {
    const int m = take.FindMarker(cut.marker);
    EXPECT_GE(m, 0) << cut.marker;
    const std::int64_t first = cut.frames < 0 ? take.frame_count() + cut.frames : cut.first;
    for (std::int64_t f = first; f < first + std::abs(cut.frames); ++f) take.SetMissing(f, m);
  }
  io::WriteTake(take, file);
  return out;
}

const prep::GapReport* ReportOf(const prep::GapFillSummary& summary, const std::string& marker) {
  for (const auto& report : summary.reports)
    if (report.marker == marker) return &report;
  return nullptr;
}

int RowOf(const GapTableModel& model, const std::string& marker) {
  for (int i = 0; i < model.rowCount(); ++i)
    if (model.row(i).marker_name == marker) return i;
  return -1;
}

QString Cell(const GapTableModel& model, int row, int column) { return model.data(model.index(row, column)).toString(); }

// Positions and flags equal bit for bit (NaN payloads too).
::testing::AssertionResult BitIdentical(const core::Take& a, const core::Take& b) {
  if (a.positions.size() != b.positions.size() || a.flags.size() != b.flags.size()) return ::testing::AssertionFailure() << "shape";
  if (std::memcmp(a.positions.data(), b.positions.data(), sizeof(float) * static_cast<std::size_t>(a.positions.size())) != 0)
    return ::testing::AssertionFailure() << "positions differ: " << SamplesMatch(a, b).message();
  if (std::memcmp(a.flags.data(), b.flags.data(), static_cast<std::size_t>(a.flags.size())) != 0)
    return ::testing::AssertionFailure() << "flags differ: " << SamplesMatch(a, b).message();
  return ::testing::AssertionSuccess();
}

// The filled marker's samples over its gap are those of `expected` (prep's own run) and flagged
// filled and edited.
void ExpectFilledAsPrep(const core::Take& lab, const core::Take& expected, const std::string& marker, std::int64_t first,
                        std::int64_t frames) {
  const int m = lab.FindMarker(marker);
  for (std::int64_t f = first; f < first + frames; ++f) {
    ASSERT_TRUE(lab.IsPresent(f, m)) << marker << " " << f;
    EXPECT_EQ(lab.Position(f, m), expected.Position(f, m)) << marker << " " << f;
    EXPECT_EQ(lab.flags(f, m), core::kFilled | core::kEdited) << marker << " " << f;
  }
}

class StudioGapManager : public ::testing::Test {
 protected:
  void Open(std::uint64_t salt) {
    session_ = GapSession(dir_ / "session", salt);
    window_ = ShownWindow();
    ASSERT_TRUE(OpenSessionAndTake(*window_, session_, FirstTake(session_)));
    // The fill works in the head frame, as prep does: wait for it.
    ASSERT_TRUE(WaitUntil([&] { return !window_->context()->head_pending(); }));
    ASSERT_TRUE(window_->context()->take()->HasHead());
    ASSERT_TRUE(window_->ShowPanel("gaps"));
    gaps_ = window_->gaps();
    ASSERT_NE(gaps_, nullptr);
  }
  bool WaitForFill() { return WaitUntil([&] { return !gaps_->busy(); }, 120000); }
  void Click(const char* name) {
    auto* button = gaps_->findChild<QPushButton*>(name);
    ASSERT_NE(button, nullptr) << name;
    QTest::mouseClick(button, Qt::LeftButton);
  }

  TempDir dir_;
  fs::path session_;
  std::unique_ptr<MainWindow> window_;
  GapManager* gaps_ = nullptr;
};

TEST_F(StudioGapManager, ListsSortsFillsAllWithReasonsAndOneUndoRestoresEverything) {
  ASSERT_NO_FATAL_FAILURE(Open(71));
  StudioContext* context = window_->context();
  const GapTableModel& model = *gaps_->model();
  const std::int64_t frames = context->take()->frames();
  ASSERT_GT(frames, 200);

  // Exactly the cut gaps, with their neighbours.
  ASSERT_EQ(model.rowCount(), 4);
  for (const Cut& cut : kCuts) {
    const int r = RowOf(model, cut.marker);
    ASSERT_GE(r, 0) << cut.marker;
    const GapRow& row = model.row(r);
    const std::int64_t first = cut.frames < 0 ? frames + cut.frames : cut.first;
    EXPECT_EQ(row.first, first) << cut.marker;
    EXPECT_EQ(row.frames, std::abs(cut.frames)) << cut.marker;
    EXPECT_DOUBLE_EQ(row.seconds, std::abs(cut.frames) / 60.0) << cut.marker;
    EXPECT_EQ(row.before, first - 1);
    EXPECT_EQ(Cell(model, r, GapTableModel::kLast).toLongLong(), first + std::abs(cut.frames) - 1);
    EXPECT_EQ(Cell(model, r, GapTableModel::kState), "missing");
  }
  const int nose = RowOf(model, "NoseTip");
  EXPECT_EQ(model.row(nose).after, frames);
  EXPECT_EQ(Cell(model, nose, GapTableModel::kAfter), "take end");
  const int chin = RowOf(model, "Chin");
  EXPECT_EQ(model.row(chin).after, 90);
  EXPECT_TRUE(Cell(model, chin, GapTableModel::kBefore).startsWith("frame 59 (")) << Cell(model, chin, GapTableModel::kBefore).toStdString();
  EXPECT_TRUE(window_->findChild<QLabel*>("gap_summary")->text().contains("4 gaps in 4 of 29 markers"))
      << window_->findChild<QLabel*>("gap_summary")->text().toStdString();

  // A click on the Frames header sorts by length, numerically (5 < 20 < 30 < 90), either way.
  QTableView* table = gaps_->table();
  QHeaderView* header = table->horizontalHeader();
  const int c = GapTableModel::kFrames;
  QTest::mouseClick(header->viewport(), Qt::LeftButton, {},
                    QPoint(header->sectionViewportPosition(c) + header->sectionSize(c) / 2, header->height() / 2));
  ASSERT_EQ(header->sortIndicatorSection(), c);
  std::vector<qlonglong> lengths;
  for (int i = 0; i < gaps_->proxy()->rowCount(); ++i) lengths.push_back(gaps_->proxy()->index(i, c).data().toLongLong());
  if (header->sortIndicatorOrder() == Qt::DescendingOrder) std::reverse(lengths.begin(), lengths.end());
  EXPECT_EQ(lengths, (std::vector<qlonglong>{5, 20, 30, 90}));

  // A click on the Chin row: the marker is selected, the cursor at the gap, the cleaning range the gap.
  const QModelIndex chin_index = gaps_->proxy()->mapFromSource(model.index(chin, GapTableModel::kMarker));
  QTest::mouseClick(table->viewport(), Qt::LeftButton, {}, table->visualRect(chin_index).center());
  EXPECT_EQ(context->selected_marker(), context->take()->lab.FindMarker("Chin"));
  EXPECT_EQ(context->frame(), 60);
  EXPECT_EQ(window_->cleaning()->findChild<QSpinBox*>("range_first")->value(), 60);
  EXPECT_EQ(window_->cleaning()->findChild<QSpinBox*>("range_last")->value(), 89);

  // Fill all, up to 1.0 s (set in the control), with prep's auto choice.
  const TakeData before = *context->take();
  gaps_->findChild<QDoubleSpinBox*>("max_gap")->setValue(1.0);
  Click("fill_all");
  ASSERT_TRUE(gaps_->busy());
  ASSERT_TRUE(WaitForFill());
  const QString status = gaps_->status();
  EXPECT_TRUE(status.startsWith("filled 2 of 4 gaps (35 samples")) << status.toStdString();
  EXPECT_EQ(context->undo_stack()->count(), 1);

  // What prep itself gives on the same take with the same options.
  prep::PrepTake expected = AsPrepTake(before);
  prep::GapFillOptions options;
  options.max_gap_s = 1.0;
  const prep::GapFillSummary summary = prep::RunGapFill(expected, {}, options);
  const core::Take& lab = context->take()->lab;
  ExpectFilledAsPrep(lab, expected.lab, "LowerLipMid", 40, 5);
  ExpectFilledAsPrep(lab, expected.lab, "Chin", 60, 30);
  // Nothing else changed: every position is prep's (the flags differ by the studio's kEdited).
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < lab.marker_count(); ++m)
      for (int k = 0; k < 3; ++k) {
        const float x = lab.Position(f, m)[k], y = expected.lab.Position(f, m)[k];
        ASSERT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << lab.marker_names[m] << " " << f;
      }
  ASSERT_EQ(model.rowCount(), 4);
  for (const char* marker : {"LowerLipMid", "Chin"}) {
    const int r = RowOf(model, marker);
    const prep::GapReport* report = ReportOf(summary, marker);
    ASSERT_NE(report, nullptr) << marker;
    ASSERT_TRUE(report->filled) << marker;
    EXPECT_TRUE(model.row(r).filled) << marker;
    EXPECT_EQ(Cell(model, r, GapTableModel::kState), "filled");
    EXPECT_EQ(Cell(model, r, GapTableModel::kMethod).toStdString(), report->method);
    EXPECT_EQ(Cell(model, r, GapTableModel::kDetail).toStdString(), report->detail);
    EXPECT_EQ(model.row(r).outcome->report->validation_rmse_mm, report->validation_rmse_mm) << marker;
    EXPECT_EQ(model.row(r).outcome->report->pchip_validation_rmse_mm, report->pchip_validation_rmse_mm) << marker;
    EXPECT_EQ(Cell(model, r, GapTableModel::kRmse), QString::number(report->validation_rmse_mm, 'f', 2));
  }
  EXPECT_GT(ReportOf(summary, "Chin")->validation_gaps, 0);  // the choice was judged on validation gaps
  const int upper = RowOf(model, "UpperLipMid");
  EXPECT_EQ(Cell(model, upper, GapTableModel::kState), "not filled");
  EXPECT_EQ(Cell(model, upper, GapTableModel::kReason), "90 frames = 1.5 s, longer than the maximum 1 s");
  EXPECT_EQ(Cell(model, RowOf(model, "NoseTip"), GapTableModel::kReason), "at the take's end (no sample after it)");
  EXPECT_TRUE(status.contains("UpperLipMid 50–139: 90 frames = 1.5 s, longer than the maximum 1 s")) << status.toStdString();
  EXPECT_TRUE(status.contains("at the take's end")) << status.toStdString();
  EXPECT_EQ(window_->findChild<QLabel*>("gap_status")->text(), status);
  EXPECT_TRUE(window_->statusBar()->currentMessage().contains("not filled")) << window_->statusBar()->currentMessage().toStdString();
  QApplication::processEvents();
  EXPECT_EQ(window_->width(), 1280);  // the long status line wraps inside the panel
  SaveWindowShot(*window_, "gap_manager_filled");
  // The panel with the window's width, every column shown (docs/images/studio_gap_manager.png):
  // the views beside it hidden for the picture.
  std::vector<QWidget*> beside;
  if (auto* splitter = qobject_cast<QSplitter*>(window_->panels()->parentWidget()))
    for (int i = 0; i < splitter->count(); ++i)
      if (splitter->widget(i) != window_->panels() && splitter->widget(i)->isVisible()) beside.push_back(splitter->widget(i));
  for (QWidget* view : beside) view->hide();
  QApplication::processEvents();
  EXPECT_TRUE(gaps_->grab().save(QString::fromStdString(ScreenshotPath("gap_manager_panel").string())));
  for (QWidget* view : beside) view->show();

  // One undo restores every sample and flag of the take, bit for bit; the head frame is
  // recomputed from them (MarkerEditCommand), within a float rounding of the head-frame stage's.
  // The table lists the four gaps again, none described as filled.
  context->Undo();
  EXPECT_TRUE(BitIdentical(context->take()->lab, before.lab));
  const core::Take& head = *context->take()->head;
  for (std::int64_t f = 0; f < frames; ++f)
    for (int m = 0; m < head.marker_count(); ++m) {
      ASSERT_EQ(head.flags(f, m), before.head->flags(f, m)) << f << " " << m;
      ASSERT_EQ(head.IsPresent(f, m), before.head->IsPresent(f, m)) << f << " " << m;
      if (head.IsPresent(f, m)) {
        ASSERT_LT((head.Position(f, m) - before.head->Position(f, m)).norm(), 1e-3f) << f << " " << m;
      }
    }
  ASSERT_EQ(model.rowCount(), 4);
  for (int r = 0; r < 4; ++r) EXPECT_NE(Cell(model, r, GapTableModel::kState), "filled") << r;
  EXPECT_TRUE(Cell(model, RowOf(model, "Chin"), GapTableModel::kMethod).isEmpty());
  // A redo fills again, and the table says so again.
  context->Redo();
  ExpectFilledAsPrep(context->take()->lab, expected.lab, "Chin", 60, 30);
  EXPECT_EQ(Cell(model, RowOf(model, "Chin"), GapTableModel::kState), "filled");

  // The cleaning panel's own fill of the end gap (its range set by a click on the row) says why
  // nothing was filled.
  const QModelIndex nose_index = gaps_->proxy()->mapFromSource(model.index(RowOf(model, "NoseTip"), GapTableModel::kMarker));
  QTest::mouseClick(table->viewport(), Qt::LeftButton, {}, table->visualRect(nose_index).center());
  EXPECT_EQ(window_->cleaning()->findChild<QSpinBox*>("range_first")->value(), frames - 20);
  bool ok = false;
  ASSERT_TRUE(WaitForJob(window_->cleaning()->Fill(), &ok));
  ASSERT_TRUE(ok);
  EXPECT_TRUE(window_->cleaning()->last_result().contains("0 samples filled by auto, 20 left missing: at the take's end (no sample after it)"))
      << window_->cleaning()->last_result().toStdString();

  // Nothing left to fill says so.
  gaps_->SelectRows({RowOf(model, "Chin")});
  EXPECT_EQ(gaps_->FillSelected(), nullptr);
  EXPECT_TRUE(gaps_->status().contains("filled already")) << gaps_->status().toStdString();
}

TEST_F(StudioGapManager, PlansWithChosenDonorsFillAsPrepDoesInOneUndo) {
  ASSERT_NO_FATAL_FAILURE(Open(73));
  StudioContext* context = window_->context();
  const GapTableModel& model = *gaps_->model();
  auto* method = gaps_->findChild<QComboBox*>("gap_method");
  auto* donors = gaps_->findChild<QListWidget*>("gap_donors");
  ASSERT_NE(method, nullptr);
  ASSERT_NE(donors, nullptr);
  ASSERT_EQ(donors->count(), context->take()->lab.marker_count());
  const auto choose = [&](Method m, const std::vector<std::string>& names) {
    method->setCurrentIndex(method->findData(int(m)));
    for (int i = 0; i < donors->count(); ++i) {
      const bool on = std::find(names.begin(), names.end(), donors->item(i)->text().toStdString()) != names.end();
      donors->item(i)->setCheckState(on ? Qt::Checked : Qt::Unchecked);
    }
  };
  const std::vector<std::string> rigid_donors = {"LipCornerLeft", "LipCornerRight", "ChinBoss"};
  const std::vector<std::string> pattern_donor = {"LowerLipLeft"};

  // Rigid from two donors is refused, naming the rule; nothing is planned or filled.
  gaps_->SelectRows({RowOf(model, "Chin")});
  choose(Method::kRigid, {"LipCornerLeft", "LipCornerRight"});
  Click("plan_selected");
  EXPECT_TRUE(gaps_->status().contains("gap_fill.donors = LipCornerLeft,LipCornerRight must name at least 3"))
      << gaps_->status().toStdString();
  EXPECT_EQ(model.row(RowOf(model, "Chin")).plan, GapPlan{});
  Click("fill_selected");
  EXPECT_FALSE(gaps_->busy());
  EXPECT_EQ(context->undo_stack()->count(), 0);

  // Chin planned rigid from three donors, LowerLipMid pattern from one; then Fill all.
  choose(Method::kRigid, rigid_donors);
  Click("plan_selected");
  EXPECT_EQ(model.row(RowOf(model, "Chin")).plan, (GapPlan{Method::kRigid, rigid_donors}));
  EXPECT_EQ(Cell(model, RowOf(model, "Chin"), GapTableModel::kPlan), "rigid: LipCornerLeft LipCornerRight ChinBoss");
  gaps_->SelectRows({RowOf(model, "LowerLipMid")});
  choose(Method::kPattern, pattern_donor);
  Click("plan_selected");
  const TakeData before = *context->take();
  gaps_->SetMaxGap(1.0);
  Click("fill_all");
  ASSERT_TRUE(WaitForFill());
  EXPECT_EQ(context->undo_stack()->count(), 1) << gaps_->status().toStdString();

  // Each as prep's RunGapFill with the same method and donors on the same take.
  const auto prep_fill = [&](const TakeData& from, Method m, const std::vector<std::string>& names,
                              prep::GapFillSummary* summary) {
    prep::PrepTake take = AsPrepTake(from);
    prep::GapFillOptions options;
    options.max_gap_s = 1.0;
    options.method = m;
    options.donors = names;
    *summary = prep::RunGapFill(take, {}, options);
    return take.lab;
  };
  prep::GapFillSummary rigid_summary, pattern_summary;
  const core::Take rigid_lab = prep_fill(before, Method::kRigid, rigid_donors, &rigid_summary);
  const core::Take pattern_lab = prep_fill(before, Method::kPattern, pattern_donor, &pattern_summary);
  const core::Take& lab = context->take()->lab;
  ExpectFilledAsPrep(lab, rigid_lab, "Chin", 60, 30);
  ExpectFilledAsPrep(lab, pattern_lab, "LowerLipMid", 40, 5);
  const prep::GapReport* rigid = ReportOf(rigid_summary, "Chin");
  const prep::GapReport* pattern = ReportOf(pattern_summary, "LowerLipMid");
  ASSERT_TRUE(rigid && pattern);
  EXPECT_EQ(rigid->method, "rigid");
  EXPECT_EQ(rigid->detail, "donors LipCornerLeft LipCornerRight ChinBoss");
  EXPECT_EQ(pattern->method, "pattern");
  EXPECT_EQ(pattern->detail, "donor LowerLipLeft");
  const int chin = RowOf(model, "Chin"), lower = RowOf(model, "LowerLipMid");
  EXPECT_EQ(Cell(model, chin, GapTableModel::kMethod), "rigid");
  EXPECT_EQ(Cell(model, chin, GapTableModel::kDetail), "donors LipCornerLeft LipCornerRight ChinBoss");
  EXPECT_EQ(Cell(model, chin, GapTableModel::kRmse), QString::number(rigid->validation_rmse_mm, 'f', 2));
  EXPECT_EQ(Cell(model, chin, GapTableModel::kPchipRmse), QString::number(rigid->pchip_validation_rmse_mm, 'f', 2));
  EXPECT_EQ(Cell(model, lower, GapTableModel::kMethod), "pattern");
  EXPECT_EQ(Cell(model, lower, GapTableModel::kDetail), "donor LowerLipLeft");
  // The plans stay with their gaps.
  EXPECT_EQ(Cell(model, lower, GapTableModel::kPlan), "pattern: LowerLipLeft");

  // The one undo takes both back.
  context->Undo();
  EXPECT_TRUE(BitIdentical(context->take()->lab, before.lab));

  // Fill selected uses the controls: spline for the Chin gap alone. (prep is compared on the take
  // as it is now: the undo recomputed the head frame from the lab samples, a float rounding away
  // from the head-frame stage's.)
  const TakeData undone = *context->take();
  gaps_->SelectRows({RowOf(model, "Chin")});
  choose(Method::kPchip, {});
  Click("fill_selected");
  ASSERT_TRUE(WaitForFill());
  prep::GapFillSummary pchip_summary;
  const core::Take pchip_lab = prep_fill(undone, Method::kPchip, {}, &pchip_summary);
  ExpectFilledAsPrep(context->take()->lab, pchip_lab, "Chin", 60, 30);
  EXPECT_FALSE(context->take()->lab.IsPresent(42, context->take()->lab.FindMarker("LowerLipMid")));
  EXPECT_EQ(Cell(model, RowOf(model, "Chin"), GapTableModel::kMethod), "pchip");
  EXPECT_EQ(gaps_->status().toStdString().rfind("filled 1 of 1 gap (30 samples", 0), 0u) << gaps_->status().toStdString();
}

}  // namespace
}  // namespace facecap::test
