#include "viewer/marker_view.h"

#include <limits>

#include <QCheckBox>
#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPushButton>
#include <QVBoxLayout>

#include "viewer/studio_context.h"
#include "viewer/vtk_gl_widget.h"

namespace facecap::viewer {

MarkerView::MarkerView(StudioContext* context, QWidget* parent)
    : QWidget(parent), context_(context), gl_(new VtkGlWidget(this)) {
  setObjectName("marker_view");
  scene_ = std::make_unique<MarkerScene>(gl_->renderer());
  auto* bar = new QHBoxLayout;
  bar->setContentsMargins(4, 2, 4, 2);
  coordinates_ = new QComboBox(this);
  coordinates_->setObjectName("coordinates");
  coordinates_->addItem("Lab frame");
  coordinates_->addItem("Head frame");
  coordinates_->setToolTip("Lab: as recorded. Head: head motion removed (prep's head-frame stage).");
  labels_ = new QCheckBox("Labels", this);
  trails_ = new QCheckBox("Trails", this);
  surface_ = new QCheckBox("Surface", this);
  axes_ = new QCheckBox("Axes", this);
  labels_->setChecked(options_.labels);
  trails_->setChecked(options_.trails);
  surface_->setChecked(options_.surface);
  axes_->setChecked(options_.axes);
  auto* reset = new QPushButton("Reset view", this);
  info_ = new QLabel(this);
  info_->setObjectName("view_info");
  bar->addWidget(coordinates_);
  for (QWidget* w : {static_cast<QWidget*>(labels_), static_cast<QWidget*>(trails_), static_cast<QWidget*>(surface_),
                     static_cast<QWidget*>(axes_), static_cast<QWidget*>(reset)})
    bar->addWidget(w);
  bar->addWidget(info_, 1);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->setSpacing(0);
  layout->addLayout(bar);
  layout->addWidget(gl_, 1);

  auto read_options = [this] {
    options_.labels = labels_->isChecked();
    options_.trails = trails_->isChecked();
    options_.surface = surface_->isChecked();
    options_.axes = axes_->isChecked();
    Refresh();
  };
  for (QCheckBox* box : {labels_, trails_, surface_, axes_}) connect(box, &QCheckBox::toggled, this, read_options);
  connect(reset, &QPushButton::clicked, this, &MarkerView::ResetCamera);
  connect(coordinates_, &QComboBox::currentIndexChanged, this, [this](int index) {
    context_->SetCoordinates(index == 1 ? CoordinateFrame::kHead : CoordinateFrame::kLab);
  });
  connect(context_, &StudioContext::CoordinatesChanged, this, [this] {
    coordinates_->setCurrentIndex(context_->coordinates() == CoordinateFrame::kHead ? 1 : 0);
    Refresh();
    ResetCamera();
  });
  connect(context_, &StudioContext::TakeOpened, this, &MarkerView::OnTakeOpened);
  connect(context_, &StudioContext::TakeClosed, this, &MarkerView::OnTakeOpened);
  connect(context_, &StudioContext::FrameChanged, this, &MarkerView::Refresh);
  connect(context_, &StudioContext::MarkerSelected, this, &MarkerView::Refresh);
  connect(context_, &StudioContext::TakeEdited, this, &MarkerView::Refresh);
  connect(context_, &StudioContext::HeadFrameReady, this, [this] {
    Refresh();
    ResetCamera();  // the head pose gives the face's front
  });
  connect(gl_, &VtkGlWidget::Clicked, this, [this](const QPointF& position) {
    const int marker = PickMarker(position);
    if (marker >= 0) context_->SelectMarker(marker);
  });
  Refresh();  // the scene's actors start in their "no take" state
}

MarkerView::~MarkerView() {
  scene_.reset();  // VTK actors go before the render window the GL widget owns
}

void MarkerView::SetOptions(const SceneOptions& options) {
  options_ = options;
  for (auto [box, value] : {std::pair{labels_, options.labels}, std::pair{trails_, options.trails},
                            std::pair{surface_, options.surface}, std::pair{axes_, options.axes}}) {
    const QSignalBlocker block(box);
    box->setChecked(value);
  }
  Refresh();
}

void MarkerView::OnTakeOpened() {
  TakeData* take = context_->take();
  const core::MarkerLayout* layout = take && take->own_layout ? &*take->own_layout
                                     : context_->session()         ? &context_->session()->context().layout
                                                                   : nullptr;
  scene_->SetTake(take, layout);
  Refresh();
  ResetCamera();
}

void MarkerView::Refresh() {
  TakeData* take = context_->take();
  if (take) {
    ComputeFramePoints(*take, context_->frame(), context_->coordinates(), points_);
  } else {
    points_ = FramePoints{};
  }
  scene_->Update(points_, context_->selected_marker(), options_);
  QString text;
  if (take) {
    int shown = 0;
    for (auto state : points_.states) shown += state != MarkerState::kMissing;
    text = QStringLiteral("%1 / %2 markers").arg(shown).arg(points_.states.size());
    if (context_->coordinates() == CoordinateFrame::kHead && points_.coordinates != CoordinateFrame::kHead)
      text += context_->head_pending() ? QStringLiteral(" · computing the head frame…")
                                       : QStringLiteral(" · lab frame shown: %1").arg(QString::fromStdString(take->head_note));
    if (const int s = context_->selected_marker(); s >= 0)
      text += QStringLiteral(" · selected %1").arg(QString::fromStdString(take->lab.marker_names[s]));
  }
  info_->setText(text);
  gl_->update();
}

void MarkerView::ResetCamera() {
  scene_->ResetCamera(points_);
  gl_->update();
}

QImage MarkerView::RenderFrame(std::int64_t frame, bool show_selection) {
  TakeData* take = context_->take();
  if (!take) return {};
  FramePoints points;
  ComputeFramePoints(*take, frame, context_->coordinates(), points);
  scene_->Update(points, show_selection ? context_->selected_marker() : -1, options_);
  QImage image = gl_->grabFramebuffer();  // renders now and reads back
  scene_->Update(points_, context_->selected_marker(), options_);
  gl_->update();
  return image;
}

std::optional<QPointF> MarkerView::ProjectMarker(int marker) const {
  if (marker < 0 || marker >= static_cast<int>(points_.states.size()) || points_.states[marker] == MarkerState::kMissing)
    return std::nullopt;
  const Eigen::Vector3d p = points_.positions[marker].cast<double>();
  QPointF widget;
  if (!gl_->WorldToWidget(p.data(), &widget)) return std::nullopt;
  return widget;
}

int MarkerView::PickMarker(const QPointF& position, double radius_px) const {
  int best = -1;
  double best_distance = radius_px;
  for (int m = 0; m < static_cast<int>(points_.states.size()); ++m) {
    const auto projected = ProjectMarker(m);
    if (!projected) continue;
    const QPointF d = *projected - position;
    const double distance = std::hypot(d.x(), d.y());
    if (distance <= best_distance) {
      best_distance = distance;
      best = m;
    }
  }
  return best;
}

}  // namespace facecap::viewer
