#include "viewer/source_finder.h"

#include <QHBoxLayout>
#include <QListWidget>
#include <QPushButton>
#include <QVBoxLayout>

#include "acquisition/audio/audio_devices.h"
#include "acquisition/qtm/discovery.h"
#include "acquisition/usb/libusb_transport.h"
#include "viewer/background_job.h"

namespace facecap::viewer {

SourceFinder::SourceFinder(QWidget* parent) : QWidget(parent), discovery_port_(acq::qtm::kDiscoveryPort) {
  setObjectName("source_finder");
  find_trackers_ = new QPushButton("Find trackers", this);
  find_trackers_->setObjectName("find_trackers");
  find_trackers_->setToolTip("QTM trackers answering UDP discovery (port 22226), as `facecap devices`");
  list_usb_ = new QPushButton("USB devices", this);
  list_usb_->setObjectName("list_usb");
  list_usb_->setToolTip("USB devices (libusb), as `facecap devices`; usb://VID:PID opens one");
  list_audio_ = new QPushButton("Audio inputs", this);
  list_audio_->setObjectName("list_audio");
  list_audio_->setToolTip("The sound server's audio inputs (PulseAudio sources, monitors of outputs included), as "
                          "`facecap devices`; click one to record audio beside the markers");
  list_ = new QListWidget(this);
  list_->setObjectName("found_sources");
  list_->setMaximumHeight(90);
  list_->setToolTip("Click a tracker or device to use it as the source");
  auto* buttons = new QHBoxLayout;
  buttons->addWidget(find_trackers_);
  buttons->addWidget(list_usb_);
  buttons->addWidget(list_audio_);
  buttons->addStretch(1);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->addLayout(buttons);
  layout->addWidget(list_);
  connect(find_trackers_, &QPushButton::clicked, this, &SourceFinder::FindTrackers);
  connect(list_usb_, &QPushButton::clicked, this, &SourceFinder::ListUsb);
  connect(list_audio_, &QPushButton::clicked, this, [this] { ListAudio(audio_server_); });
  connect(list_, &QListWidget::itemClicked, this, &SourceFinder::Choose);
  connect(list_, &QListWidget::itemActivated, this, &SourceFinder::Choose);
}

void SourceFinder::Choose(QListWidgetItem* item) {
  if (!item) return;
  const QString url = item->data(kUrlRole).toString();
  if (url.isEmpty()) return;
  if (item->data(kKindRole).toInt() == kAudio) emit AudioSourceChosen(url);
  else emit SourceChosen(url);
}

void SourceFinder::ShowEntries(Kind kind, const QList<QPair<QString, QString>>& items, const QString& nothing) {
  for (int i = list_->count() - 1; i >= 0; --i)
    if (list_->item(i)->data(kKindRole).toInt() == kind) delete list_->takeItem(i);
  auto add = [&](const QString& label, const QString& url) {
    auto* item = new QListWidgetItem(label, list_);
    item->setData(kUrlRole, url);
    item->setData(kKindRole, kind);
    if (url.isEmpty()) item->setFlags(Qt::ItemIsEnabled);  // an explanation, not a choice
  };
  if (items.isEmpty()) add(nothing, {});
  for (const auto& [label, url] : items) add(label, url);
}

BackgroundJob* SourceFinder::FindTrackers() {
  find_trackers_->setEnabled(false);
  find_trackers_->setText("Finding…");
  acq::qtm::DiscoveryOptions options;
  options.port = discovery_port_;
  options.wait = std::chrono::milliseconds(discovery_wait_ms_);
  // The wait (1 s) would freeze the window on the UI thread, so discovery runs as a job.
  auto* job = BackgroundJob::Start(this, "tracker discovery", [this, options](const JobControl& control) -> std::function<void()> {
    const std::vector<acq::qtm::DiscoveredTracker> found = acq::qtm::DiscoverTrackers(options, &control.cancel);
    control.ThrowIfCancelled();
    QList<QPair<QString, QString>> items;
    for (const auto& tracker : found) {
      const QString url = QString::fromStdString(tracker.Url());
      items.append({QString("%1  —  %2:%3  %4").arg(url, QString::fromStdString(tracker.host)).arg(tracker.port)
                        .arg(QString::fromStdString(tracker.info)),
                    url});
    }
    const QString nothing = QString("no QTM tracker answered discovery on UDP %1 within %2 ms")
                                .arg(options.port).arg(options.wait.count());
    return [this, items, nothing] { ShowEntries(kTracker, items, nothing); };
  });
  connect(job, &BackgroundJob::Finished, this, [this] {
    find_trackers_->setEnabled(true);
    find_trackers_->setText("Find trackers");
  });
  return job;
}

BackgroundJob* SourceFinder::ListUsb() {
  list_usb_->setEnabled(false);
  // Reading string descriptors opens each device, which can take a while: a worker thread.
  auto* job = BackgroundJob::Start(this, "USB devices", [this](const JobControl&) -> std::function<void()> {
    std::string error;
    const std::vector<acq::UsbDeviceInfo> devices = acq::ListUsbDevices(&error);
    QList<QPair<QString, QString>> items;
    for (const auto& d : devices) {
      const QString url = QString("usb://%1:%2").arg(static_cast<uint>(d.vendor_id), 4, 16, QChar('0')).arg(static_cast<uint>(d.product_id), 4, 16, QChar('0'));
      QString label = QString("%1  —  bus %2 address %3").arg(url).arg(static_cast<int>(d.bus)).arg(static_cast<int>(d.address));
      const QString strings = QString::fromStdString((d.manufacturer + " " + d.product)).trimmed();
      if (!strings.isEmpty()) label += "  " + strings;
      if (!d.known_name.empty()) label += "  [" + QString::fromStdString(d.known_name) + "]";
      items.append({label, url});
    }
    const QString nothing = "no USB devices found" + (error.empty() ? QString() : ": " + QString::fromStdString(error));
    return [this, items, nothing] { ShowEntries(kUsb, items, nothing); };
  });
  connect(job, &BackgroundJob::Finished, this, [this] { list_usb_->setEnabled(true); });
  return job;
}

BackgroundJob* SourceFinder::ListAudio(const QString& server) {
  list_audio_->setEnabled(false);
  acq::AudioListOptions options;
  options.server = server.toStdString();
  // Asking the sound server waits for its answer (up to 2 s when it does not answer).
  auto* job = BackgroundJob::Start(this, "audio inputs", [this, options](const JobControl&) -> std::function<void()> {
    std::string error;
    const std::vector<acq::AudioDeviceInfo> sources = acq::ListAudioSources(&error, options);
    QList<QPair<QString, QString>> items;
    for (const auto& s : sources) {
      const QString url = QString::fromStdString(s.Url());
      items.append({QString("%1  —  %2 Hz, %3 channels%4  %5").arg(url).arg(s.rate_hz).arg(s.channels)
                        .arg(s.is_monitor ? " (monitor)" : "").arg(QString::fromStdString(s.description)),
                    url});
    }
    const QString nothing = "no audio inputs" + (error.empty() ? QString() : ": " + QString::fromStdString(error));
    return [this, items, nothing] { ShowEntries(kAudio, items, nothing); };
  });
  connect(job, &BackgroundJob::Finished, this, [this] { list_audio_->setEnabled(true); });
  return job;
}

}  // namespace facecap::viewer
