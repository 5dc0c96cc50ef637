#include "viewer/graph_pane.h"

#include <algorithm>

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QVBoxLayout>

#include "viewer/studio_context.h"

namespace facecap::viewer {

GraphPane::GraphPane(StudioContext* context, QWidget* parent) : QWidget(parent), context_(context) {
  setObjectName("graph_pane");
  plots_ = new GraphPlots(context_, this);

  auto* shown = new QHBoxLayout;
  shown->addWidget(new QLabel("Plots:", this));
  for (int a = 0; a < kGraphAxisCount; ++a) {
    const auto axis = static_cast<GraphAxis>(a);
    auto* box = new QCheckBox(ToString(axis), this);
    box->setObjectName(QString("graph_show_%1").arg(ToString(axis)));
    box->setChecked(true);
    connect(box, &QCheckBox::toggled, this, [this, axis](bool on) { plots_->SetAxisShown(axis, on); });
    shown->addWidget(box);
  }
  shown->addSpacing(16);
  auto* pin = new QPushButton("Pin selected", this);
  pin->setObjectName("graph_pin");
  pin->setToolTip("Keep the selected marker in the graph when another one is selected");
  connect(pin, &QPushButton::clicked, this, [this] { PinMarker(context_->selected_marker()); });
  shown->addWidget(pin);
  marker_list_ = new QComboBox(this);
  marker_list_->setObjectName("graph_marker_list");
  marker_list_->setMinimumContentsLength(12);
  shown->addWidget(marker_list_);
  auto* add = new QPushButton("Add marker", this);
  add->setObjectName("graph_add_marker");
  connect(add, &QPushButton::clicked, this, [this] { AddMarker(marker_list_->currentText()); });
  shown->addWidget(add);
  auto* clear = new QPushButton("Clear", this);
  clear->setObjectName("graph_clear");
  clear->setToolTip("Show only the selected marker");
  connect(clear, &QPushButton::clicked, this, &GraphPane::ClearPinned);
  shown->addWidget(clear);
  shown->addStretch(1);

  // One row of scale controls for the plot chosen in its box.
  auto* scale = new QHBoxLayout;
  scale->addWidget(new QLabel("Scale of", this));
  scale_axis_ = new QComboBox(this);
  scale_axis_->setObjectName("graph_scale_axis");
  for (int a = 0; a < kGraphAxisCount; ++a) scale_axis_->addItem(ToString(static_cast<GraphAxis>(a)), a);
  scale->addWidget(scale_axis_);
  scale_fixed_ = new QCheckBox("fixed", this);
  scale_fixed_->setObjectName("graph_scale_fixed");
  scale_fixed_->setToolTip("Off: the plot's limits follow the visible data (with a 5 % margin)");
  scale->addWidget(scale_fixed_);
  scale_min_ = new QDoubleSpinBox(this);
  scale_max_ = new QDoubleSpinBox(this);
  scale_min_->setObjectName("graph_scale_min");
  scale_max_->setObjectName("graph_scale_max");
  for (QDoubleSpinBox* box : {scale_min_, scale_max_}) {
    box->setRange(-1e6, 1e6);
    box->setDecimals(2);
    box->setKeyboardTracking(false);
  }
  scale->addWidget(new QLabel("min", this));
  scale->addWidget(scale_min_);
  scale->addWidget(new QLabel("max", this));
  scale->addWidget(scale_max_);
  auto* lock = new QPushButton("Lock", this);
  lock->setObjectName("graph_scale_lock");
  lock->setToolTip("Fix the plot's limits at those shown now");
  connect(lock, &QPushButton::clicked, this, [this] { plots_->LockScale(ScaleAxis()); });
  scale->addWidget(lock);
  scale_note_ = new QLabel(this);
  scale_note_->setObjectName("graph_scale_note");
  scale->addWidget(scale_note_);
  scale->addStretch(1);
  connect(scale_axis_, &QComboBox::currentIndexChanged, this, &GraphPane::ShowScale);
  connect(scale_fixed_, &QCheckBox::toggled, this, [this](bool on) {
    if (on) plots_->LockScale(ScaleAxis());
    else plots_->SetAutoScale(ScaleAxis());
  });
  auto apply_limits = [this] {
    if (plots_->SetFixedScale(ScaleAxis(), scale_min_->value(), scale_max_->value())) {
      scale_note_->clear();
      return;
    }
    scale_note_->setText(QString("min %1 must be below max %2").arg(scale_min_->value()).arg(scale_max_->value()));
    ShowScale();
  };
  connect(scale_min_, &QDoubleSpinBox::valueChanged, this, apply_limits);
  connect(scale_max_, &QDoubleSpinBox::valueChanged, this, apply_limits);
  connect(plots_, &GraphPlots::ScalesChanged, this, &GraphPane::ShowScale);

  legend_ = new QLabel(this);
  legend_->setObjectName("graph_legend");
  legend_->setTextFormat(Qt::RichText);

  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(4, 2, 4, 2);
  layout->setSpacing(2);
  layout->addLayout(shown);
  layout->addLayout(scale);
  layout->addWidget(legend_);
  layout->addWidget(plots_, 1);

  connect(plots_, &GraphPlots::RangeSelected, this, &GraphPane::RangeSelected);
  connect(context_, &StudioContext::TakeOpened, this, [this] {
    FillMarkerList();
    UpdateShown();
  });
  connect(context_, &StudioContext::TakeClosed, this, [this] {
    FillMarkerList();
    UpdateShown();
  });
  connect(context_, &StudioContext::MarkerSelected, this, &GraphPane::UpdateShown);
  FillMarkerList();
  UpdateShown();
  ShowScale();
}

GraphAxis GraphPane::ScaleAxis() const { return static_cast<GraphAxis>(std::max(0, scale_axis_->currentIndex())); }

void GraphPane::ShowScale() {
  const GraphAxis axis = ScaleAxis();
  const auto [lo, hi] = plots_->ScaleLimits(axis);
  const QSignalBlocker block_fixed(scale_fixed_), block_min(scale_min_), block_max(scale_max_);
  scale_fixed_->setChecked(plots_->scale_fixed(axis));
  scale_min_->setValue(lo);
  scale_max_->setValue(hi);
  scale_min_->setSuffix(QString(" ") + UnitOf(axis));
  scale_max_->setSuffix(QString(" ") + UnitOf(axis));
}

void GraphPane::FillMarkerList() {
  marker_list_->clear();
  if (const TakeData* take = context_->take())
    for (const std::string& name : take->lab.marker_names) marker_list_->addItem(QString::fromStdString(name));
}

bool GraphPane::PinMarker(int marker) {
  const TakeData* take = context_->take();
  if (!take || marker < 0 || marker >= take->lab.marker_count()) return false;
  const std::string& name = take->lab.marker_names[marker];
  if (std::find(pinned_.begin(), pinned_.end(), name) == pinned_.end()) pinned_.push_back(name);
  UpdateShown();
  return true;
}

bool GraphPane::AddMarker(const QString& name) {
  const TakeData* take = context_->take();
  return take && PinMarker(take->lab.FindMarker(name.toStdString()));
}

void GraphPane::ClearPinned() {
  pinned_.clear();
  UpdateShown();
}

void GraphPane::UpdateShown() {
  std::vector<int> markers;
  const TakeData* take = context_->take();
  if (take) {
    if (context_->selected_marker() >= 0) markers.push_back(context_->selected_marker());
    // Pinned by name: a take whose file orders its markers otherwise shows the same ones.
    for (const std::string& name : pinned_)
      if (const int m = take->lab.FindMarker(name); m >= 0 && std::find(markers.begin(), markers.end(), m) == markers.end())
        markers.push_back(m);
  }
  plots_->SetMarkers(markers);
  QStringList entries;
  for (int i = 0; i < static_cast<int>(markers.size()); ++i)
    entries << QString("<span style='color:%1'>&#9632;</span> %2%3")
                   .arg(GraphPlots::ColorOf(i).name(), QString::fromStdString(take->lab.marker_names[markers[i]]),
                        i == 0 && context_->selected_marker() == markers[0] ? " (selected)" : "");
  legend_->setText(entries.isEmpty() ? QString("no markers: select one in the 3D view or add one") : entries.join("&nbsp;&nbsp;&nbsp;"));
}

QStringList GraphPane::LegendNames() const {
  QStringList names;
  if (const TakeData* take = context_->take())
    for (int m : shown_markers()) names << QString::fromStdString(take->lab.marker_names[m]);
  return names;
}

}  // namespace facecap::viewer
