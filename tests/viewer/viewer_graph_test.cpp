// The graph pane (issue 19, "Cleaning"): readouts equal to the take's samples in the lab and head
// frames for overlaid markers, speed as the central difference, missing samples as "—" and breaks,
// the column envelope of an hour-long take against brute force, drag → time selection and the
// cleaning range, click → frame, wheel → the shared view range the timeline follows, fixed and
// auto scales, and the legend. Takes are built in memory (seeded) and shown with ShowTake.
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <QApplication>
#include <QCheckBox>
#include <QDockWidget>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QMouseEvent>
#include <QPushButton>
#include <QSignalSpy>
#include <QSpinBox>
#include <QTest>
#include <QWheelEvent>

#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/graph_pane.h"
#include "viewer/graph_series.h"
#include "viewer/main_window.h"
#include "viewer/studio_context.h"
#include "viewer/studio_options.h"
#include "viewer/timeline_panel.h"
#include "viewer/timeline_tracks.h"

namespace facecap::test {
namespace {

using namespace facecap::viewer;

constexpr double kRate = 100.0;
constexpr std::int64_t kFrames = 6000;  // 60 s: more frames than pixel columns when all is in view

// Three markers moving smoothly (random amplitudes and phases from the seed), and a head-frame
// copy that differs from the lab (rotated and shifted), so a readout shows which one it read.
TakeData MakeTake(std::uint64_t salt) {
  std::mt19937_64 rng = Rng(salt);
  std::uniform_real_distribution<double> amplitude(2.0, 20.0), phase(0.0, 6.28), offset(-100.0, 100.0);
  TakeData take;
  take.id = "graph-test";
  take.synthetic = true;
  take.lab = core::Take({"A", "B", "C"}, kFrames, kRate);
  take.head = core::Take({"A", "B", "C"}, kFrames, kRate);
  for (int m = 0; m < 3; ++m)
    for (int c = 0; c < 3; ++c) {
      const double a = amplitude(rng), ph = phase(rng), o = offset(rng);
      for (std::int64_t f = 0; f < kFrames; ++f) {
        const double v = o + a * std::sin(2.0 * M_PI * 0.7 * f / kRate + ph);
        take.lab.positions(f, 3 * m + c) = static_cast<float>(v);
        take.head->positions(f, 3 * m + ((c + 1) % 3)) = static_cast<float>(-0.5 * v + 7.0);
      }
    }
  take.lab.flags.setConstant(core::kMeasured);
  take.head->flags.setConstant(core::kMeasured);
  take.roles.assign(3, core::MarkerRole::kOther);
  take.layout_index.assign(3, -1);
  take.head_pose = Eigen::MatrixXd::Constant(kFrames, 12, std::numeric_limits<double>::quiet_NaN());
  return take;
}

QString Printed(double v) { return QString::number(v, 'f', 2); }

struct GraphWindow {
  std::unique_ptr<MainWindow> window = ShownWindow();
  GraphPane* pane = window->graph();
  GraphPlots* plots = pane->plots();
  StudioContext* context = window->context();

  explicit GraphWindow(TakeData take) {
    window->graph_dock()->show();
    window->resizeDocks({window->graph_dock()}, {420}, Qt::Vertical);
    EXPECT_TRUE(context->ShowTake(std::move(take)));
    context->SelectMarker(0);
    EXPECT_TRUE(pane->AddMarker("B"));
    QTest::qWait(50);
  }
};

TEST(ViewerGraph, ReadoutsEqualTheSamplesInLabAndHeadForTwoMarkers) {
  GraphWindow w(MakeTake(1));
  ASSERT_EQ(w.pane->shown_markers(), (std::vector<int>{0, 1}));
  // The legend names the markers shown, the selected one first.
  const QString legend = w.window->findChild<QLabel*>("graph_legend")->text();
  EXPECT_TRUE(legend.contains("A (selected)")) << legend.toStdString();
  EXPECT_TRUE(legend.contains("B")) << legend.toStdString();
  EXPECT_EQ(w.pane->LegendNames(), (QStringList{"A", "B"}));
  const TakeData& take = *w.context->take();
  for (CoordinateFrame frame : {CoordinateFrame::kLab, CoordinateFrame::kHead}) {
    w.context->SetCoordinates(frame);
    const core::Take& source = frame == CoordinateFrame::kHead ? *take.head : take.lab;
    for (std::int64_t f : {std::int64_t{1}, std::int64_t{123}, kFrames - 2}) {
      w.context->SetFrame(f);
      for (int i = 0; i < 2; ++i) {
        const int m = w.pane->shown_markers()[i];
        for (int c = 0; c < 3; ++c) {
          const float sample = source.positions(f, 3 * m + c);
          EXPECT_EQ(w.plots->Series(i).ValueAt(static_cast<GraphAxis>(c), f), sample);
          EXPECT_EQ(w.plots->CursorValue(static_cast<GraphAxis>(c), i), Printed(sample)) << "frame " << f << " marker " << m << " axis " << c;
        }
        // Speed: the central difference at the take's rate.
        const Eigen::Vector3d step = (source.Position(f + 1, m) - source.Position(f - 1, m)).cast<double>();
        const double speed = step.norm() * kRate / 2.0;
        EXPECT_NEAR(w.plots->Series(i).ValueAt(GraphAxis::kSpeed, f), speed, 1e-3 * speed);
        EXPECT_EQ(w.plots->CursorValue(GraphAxis::kSpeed, i), Printed(static_cast<float>(speed)));
      }
    }
  }
  // The take's first and last frames have no neighbour on one side: no speed.
  w.context->SetFrame(0);
  EXPECT_EQ(w.plots->CursorValue(GraphAxis::kSpeed, 0), "\u2014");
  // Hovering shows the values at the mouse's time.
  w.context->SetCoordinates(CoordinateFrame::kLab);
  const QRect plot = w.plots->PlotRect(GraphAxis::kX);
  const QPoint at(plot.left() + plot.width() / 3, plot.center().y());
  // Delivered straight to the widget: QTest::mouseMove goes through the X server's cursor, whose
  // event can arrive after the checks below on a busy machine (a busy fresh-clone run failed so).
  QMouseEvent move(QEvent::MouseMove, QPointF(at), w.plots->mapToGlobal(QPointF(at)), Qt::NoButton, Qt::NoButton,
                   Qt::NoModifier);
  QApplication::sendEvent(w.plots, &move);
  const std::int64_t hover_frame = std::llround(w.plots->XToTime(at.x()) * kRate);
  EXPECT_NEAR(w.plots->hover_time_s(), w.plots->XToTime(at.x()), 1e-12);
  EXPECT_EQ(w.plots->HoverValue(GraphAxis::kY, 1), Printed(take.lab.positions(hover_frame, 3 * 1 + 1)));
  w.context->SetTimeSelection(1.0, 2.5);
  SaveWindowShot(*w.window, "graph_pane");
}

TEST(ViewerGraph, MissingSampleReadsDashAndBreaksTheLine) {
  TakeData take = MakeTake(2);
  take.lab.SetMissing(200, 1);
  take.head->SetMissing(200, 1);
  for (std::int64_t f = 300; f < 310; ++f) take.lab.flags(f, 0) = core::kFilled | core::kEdited;
  GraphWindow w(std::move(take));
  w.context->SetFrame(200);
  EXPECT_TRUE(std::isnan(w.plots->Series(1).ValueAt(GraphAxis::kX, 200)));
  for (int c = 0; c < 4; ++c) EXPECT_EQ(w.plots->CursorValue(static_cast<GraphAxis>(c), 1), "\u2014");
  EXPECT_NE(w.plots->CursorValue(GraphAxis::kX, 0), "\u2014");
  // Speed next to the gap has no central difference either.
  for (std::int64_t f : {199, 201}) {
    w.context->SetFrame(f);
    EXPECT_EQ(w.plots->CursorValue(GraphAxis::kSpeed, 1), "\u2014");
    EXPECT_NE(w.plots->CursorValue(GraphAxis::kX, 1), "\u2014");
  }
  // Zoomed in (samples drawn one by one) and zoomed out (column envelope): B's line has a break
  // at the gap, A's none; A's filled samples are marked as filled there.
  for (auto [t0, t1, enveloped] : {std::tuple{1.5, 3.5, false}, std::tuple{0.0, kFrames / kRate, true}}) {
    w.context->SetViewRange(t0, t1);
    for (GraphAxis axis : {GraphAxis::kX, GraphAxis::kSpeed}) {
      EXPECT_EQ(w.plots->Trace(axis, 1).enveloped, enveloped);
      // Zoomed out the column holding the gap stands alone: two breaks around it.
      EXPECT_EQ(w.plots->Trace(axis, 1).piece_count(), enveloped ? 3u : 2u) << t0 << "-" << t1;
      EXPECT_EQ(w.plots->Trace(axis, 0).piece_count(), 1u);
    }
    bool filled = false, missing = false;
    for (const ColumnRun& run : w.plots->Trace(GraphAxis::kX, 0).runs) filled |= run.state == MarkerState::kFilled;
    for (const ColumnRun& run : w.plots->Trace(GraphAxis::kX, 1).runs) missing |= run.state == MarkerState::kMissing;
    EXPECT_TRUE(filled);
    EXPECT_TRUE(missing);
    const int gap_column = static_cast<int>(std::floor(w.plots->TimeToX(2.0))) - w.plots->PlotRect(GraphAxis::kX).left();
    bool covers = false;
    for (const ColumnRun& run : w.plots->Trace(GraphAxis::kX, 1).runs)
      covers |= run.state == MarkerState::kMissing && run.first <= gap_column && gap_column < run.end;
    EXPECT_TRUE(covers) << "column " << gap_column;
  }
}

TEST(ViewerGraph, ColumnEnvelopeOfAnHourContainsEverySample) {
  // An hour at 60 Hz: a random walk with random gaps and filled stretches.
  constexpr std::int64_t kHour = 216000;
  std::mt19937_64 rng = Rng(3);
  std::normal_distribution<float> step(0.0f, 0.4f);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<float> values(kHour);
  std::vector<MarkerState> states(kHour, MarkerState::kMeasured);
  float v = 0.0f;
  for (std::int64_t f = 0; f < kHour; ++f) {
    v += step(rng);
    values[f] = v;
    if (u(rng) < 0.002) {
      const std::int64_t end = std::min<std::int64_t>(kHour, f + 1 + static_cast<std::int64_t>(u(rng) * 400));
      const bool gap = u(rng) < 0.5;
      for (; f < end; ++f) {
        v += step(rng);
        values[f] = gap ? std::numeric_limits<float>::quiet_NaN() : v;
        states[f] = gap ? MarkerState::kMissing : MarkerState::kFilled;
      }
      --f;
    }
  }
  for (auto [t0, t1, columns] : {std::tuple{0.0, 3600.0, 1280}, std::tuple{123.4, 2345.6, 977}, std::tuple{10.0, 20.0, 300}}) {
    const ColumnEnvelope envelope = ComputeEnvelope(values, states, 60.0, t0, t1, columns);
    std::vector<float> lo(columns, std::numeric_limits<float>::infinity()), hi(columns, -std::numeric_limits<float>::infinity());
    std::vector<std::uint8_t> marks(columns, 0);
    std::int64_t counted = 0;
    for (std::int64_t f = 0; f < kHour; ++f) {
      const int c = SampleColumn(f, 60.0, t0, t1, columns);
      if (c < 0 || c >= columns) continue;
      ++counted;
      if (states[f] == MarkerState::kMissing) marks[c] |= ColumnEnvelope::kMarkMissing;
      if (states[f] == MarkerState::kFilled) marks[c] |= ColumnEnvelope::kMarkFilled;
      if (!std::isfinite(values[f])) continue;
      lo[c] = std::min(lo[c], values[f]);
      hi[c] = std::max(hi[c], values[f]);
    }
    // Every sample in the range counted once: the range's frames.
    EXPECT_NEAR(static_cast<double>(counted), (t1 - t0) * 60.0, 1.0);
    for (int c = 0; c < columns; ++c) {
      if (std::isinf(lo[c])) {
        EXPECT_TRUE(std::isnan(envelope.min[c]) && std::isnan(envelope.max[c])) << "column " << c;
      } else {
        EXPECT_EQ(envelope.min[c], lo[c]) << "column " << c;
        EXPECT_EQ(envelope.max[c], hi[c]) << "column " << c;
      }
      EXPECT_EQ(envelope.marks[c], marks[c]) << "column " << c;
    }
  }
  // A column is [t0 + c·w, t0 + (c+1)·w): the sample at exactly t0 + w opens column 1.
  EXPECT_EQ(SampleColumn(60, 60.0, 0.0, 10.0, 10), 1);
  EXPECT_EQ(SampleColumn(59, 60.0, 0.0, 10.0, 10), 0);
}

TEST(ViewerGraph, ValueAxisTicksAreRoundNumbersInRange) {
  double step = 0.0;
  EXPECT_EQ(NiceTicks(-120.3, -53.5, 3, &step), (std::vector<double>{-120.0, -100.0, -80.0, -60.0}));
  EXPECT_EQ(step, 20.0);
  EXPECT_EQ(NiceTicks(-0.3, 0.45, 3, &step), (std::vector<double>{-0.2, 0.0, 0.2, 0.4}));
  EXPECT_EQ(NiceTicks(0.0, 60.0, 12, &step).size(), 13u);  // 0, 5, …, 60 s
  EXPECT_TRUE(NiceTicks(1.0, 1.0, 3).empty());
}

TEST(ViewerGraph, DragSelectsTimeAndCleaningRangeClickSetsFrame) {
  GraphWindow w(MakeTake(4));
  const QRect plot = w.plots->PlotRect(GraphAxis::kY);
  ASSERT_GT(plot.width(), 200);
  const int y = plot.center().y(), x1 = plot.left() + plot.width() / 5, x2 = plot.left() + plot.width() * 3 / 5;
  QSignalSpy selected(w.context, &StudioContext::TimeSelectionChanged);
  QTest::mousePress(w.plots, Qt::LeftButton, {}, QPoint(x1, y));
  QTest::mouseMove(w.plots, QPoint((x1 + x2) / 2, y));
  QTest::mouseMove(w.plots, QPoint(x2, y));
  QTest::mouseRelease(w.plots, Qt::LeftButton, {}, QPoint(x2, y));
  EXPECT_GE(selected.count(), 1);
  const auto& selection = w.context->time_selection();
  EXPECT_NEAR(selection.t0_s, w.plots->XToTime(x1), 1e-9);
  EXPECT_NEAR(selection.t1_s, w.plots->XToTime(x2), 1e-9);
  // The selection's frames are the cleaning panel's range.
  const auto first = static_cast<int>(std::ceil(selection.t0_s * kRate - 1e-9));
  const auto last = static_cast<int>(std::floor(selection.t1_s * kRate + 1e-9));
  EXPECT_EQ(w.window->findChild<QSpinBox*>("range_first")->value(), first);
  EXPECT_EQ(w.window->findChild<QSpinBox*>("range_last")->value(), last);
  // A click sets the frame under it and keeps the selection.
  const int x3 = plot.left() + plot.width() * 4 / 5;
  QTest::mouseClick(w.plots, Qt::LeftButton, {}, QPoint(x3, y));
  EXPECT_EQ(w.context->frame(), std::llround(w.plots->XToTime(x3) * kRate));
  EXPECT_NEAR(w.context->time_selection().t0_s, w.plots->XToTime(x1), 1e-9);
}

TEST(ViewerGraph, WheelZoomsTheSharedViewAndTheTimelineFollows) {
  GraphWindow w(MakeTake(5));
  TimelineTracks* tracks = w.window->timeline()->tracks();
  const auto before = w.context->view_range();
  const double left_x = tracks->TimeToX(before.t0_s), right_x = tracks->TimeToX(before.t1_s);
  const QRect plot = w.plots->PlotRect(GraphAxis::kZ);
  const QPointF at(plot.left() + plot.width() * 0.3, plot.center().y());
  const double t = w.plots->XToTime(at.x());
  QWheelEvent wheel(at, w.plots->mapToGlobal(at), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::NoModifier, Qt::NoScrollPhase, false);
  QApplication::sendEvent(w.plots, &wheel);
  const auto after = w.context->view_range();
  EXPECT_NEAR(after.t0_s, t - (t - before.t0_s) * 0.8, 1e-9);
  EXPECT_NEAR(after.t1_s, t + (before.t1_s - t) * 0.8, 1e-9);
  EXPECT_NEAR(w.plots->XToTime(at.x()), t, 1e-9);  // the time under the mouse stays there
  // The timeline shows the new range across the same pixels.
  EXPECT_NEAR(tracks->TimeToX(after.t0_s), left_x, 1e-6);
  EXPECT_NEAR(tracks->TimeToX(after.t1_s), right_x, 1e-6);
  // And the other way: the timeline's view is the graph's.
  tracks->SetView(1.0, 2.0);
  EXPECT_NEAR(w.plots->XToTime(plot.left()), 1.0, 1e-9);
  EXPECT_NEAR(w.plots->XToTime(plot.left() + plot.width()), 2.0, 1e-9);
}

TEST(ViewerGraph, FixedScaleKeepsItsLimitsAutoFollowsTheData) {
  GraphWindow w(MakeTake(6));
  auto shift_marker_a = [&](float mm) {
    TakeData* take = w.context->take();
    for (std::int64_t f = 0; f < take->frames(); ++f) take->lab.positions(f, 0) += mm;
    w.context->NotifyTakeEdited();
  };
  const auto auto_before = w.plots->ScaleLimits(GraphAxis::kX);
  EXPECT_FALSE(w.plots->scale_fixed(GraphAxis::kX));
  shift_marker_a(500.0f);
  const auto auto_after = w.plots->ScaleLimits(GraphAxis::kX);
  EXPECT_GT(auto_after.second, auto_before.second + 400.0);  // auto follows the data
  // Lock: the limits stay when the data move again.
  w.plots->LockScale(GraphAxis::kX);
  EXPECT_TRUE(w.plots->scale_fixed(GraphAxis::kX));
  shift_marker_a(-1000.0f);
  EXPECT_EQ(w.plots->ScaleLimits(GraphAxis::kX), auto_after);
  // Typed limits through the pane's boxes; a minimum above the maximum is refused and said.
  auto* min_box = w.window->findChild<QDoubleSpinBox*>("graph_scale_min");
  auto* max_box = w.window->findChild<QDoubleSpinBox*>("graph_scale_max");
  auto* fixed = w.window->findChild<QCheckBox*>("graph_scale_fixed");
  ASSERT_TRUE(min_box && max_box && fixed);
  max_box->setValue(75.0);
  min_box->setValue(-25.0);
  EXPECT_EQ(w.plots->ScaleLimits(GraphAxis::kX), std::make_pair(-25.0, 75.0));
  min_box->setValue(100.0);
  EXPECT_EQ(w.plots->ScaleLimits(GraphAxis::kX), std::make_pair(-25.0, 75.0));
  EXPECT_TRUE(w.window->findChild<QLabel*>("graph_scale_note")->text().contains("must be below"));
  // Back to auto: the limits follow the (moved) data again.
  fixed->setChecked(false);
  EXPECT_FALSE(w.plots->scale_fixed(GraphAxis::kX));
  EXPECT_LT(w.plots->ScaleLimits(GraphAxis::kX).first, auto_before.first - 400.0);
  // Hiding a plot gives the others its height.
  const int height = w.plots->PlotRect(GraphAxis::kY).height();
  w.window->findChild<QCheckBox*>("graph_show_x")->setChecked(false);
  EXPECT_TRUE(w.plots->PlotRect(GraphAxis::kX).isEmpty());
  EXPECT_GT(w.plots->PlotRect(GraphAxis::kY).height(), height);
}

TEST(ViewerGraph, PinnedMarkersStayWhenTheSelectionMoves) {
  GraphWindow w(MakeTake(7));
  w.pane->ClearPinned();
  ASSERT_EQ(w.pane->shown_markers(), (std::vector<int>{0}));
  w.window->findChild<QPushButton*>("graph_pin")->click();
  w.context->SelectMarker(2);
  EXPECT_EQ(w.pane->shown_markers(), (std::vector<int>{2, 0}));
  EXPECT_EQ(w.pane->LegendNames(), (QStringList{"C", "A"}));
  EXPECT_FALSE(w.pane->AddMarker("NoSuchMarker"));
  w.context->SelectMarker(-1);
  EXPECT_EQ(w.pane->shown_markers(), (std::vector<int>{0}));
}

TEST(ViewerGraph, CommandLineShowsTheGraphWithMarkersAndASelection) {
  int code = -1;
  const auto options = ParseStudioOptions({"facecap-studio", "/s", "--take", "t1", "--graph-marker", "Chin", "--graph-marker",
                                           "NoseTip", "--selection", "1.5:3.25"}, &code);
  ASSERT_TRUE(options);
  EXPECT_TRUE(options->graph);
  EXPECT_EQ(options->graph_markers, (QStringList{"Chin", "NoseTip"}));
  ASSERT_TRUE(options->selection);
  EXPECT_EQ(*options->selection, std::make_pair(1.5, 3.25));
  EXPECT_TRUE(ParseStudioOptions({"facecap-studio", "--graph"}, &code)->graph);
  for (const char* bad : {"3:1", "x:2", "1.5", "-1:2"}) {
    EXPECT_FALSE(ParseStudioOptions({"facecap-studio", "/s", "--take", "t1", "--selection", bad}, &code)) << bad;
    EXPECT_EQ(code, 2);
  }
  EXPECT_FALSE(ParseStudioOptions({"facecap-studio", "--graph-marker", "Chin"}, &code));  // no take
}

}  // namespace
}  // namespace facecap::test
