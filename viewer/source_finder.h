#pragma once
// The recording panel's source finder: "Find trackers" broadcasts QTM UDP discovery
// (acq::qtm::DiscoverTrackers, as `facecap devices`) and "USB devices" enumerates libusb
// (acq::ListUsbDevices) and "Audio inputs" lists the sound server's sources
// (acq::ListAudioSources: devices and sinks' monitors), each on a worker thread; the answers are
// listed (tracker: host, port, name; USB: VID:PID, bus/address, strings; audio: pulse://NAME,
// rate, channels) and choosing one emits its URL (qtm://host:port, usb://VID:PID as SourceChosen,
// pulse://NAME as AudioSourceChosen). An empty answer is shown as a line saying so, with the reason when known.
#include <cstdint>

#include <QList>
#include <QPair>
#include <QString>
#include <QWidget>

class QLabel;
class QListWidget;
class QListWidgetItem;
class QPushButton;

namespace facecap::viewer {

class BackgroundJob;

class SourceFinder : public QWidget {
  Q_OBJECT

 public:
  explicit SourceFinder(QWidget* parent = nullptr);

  QListWidget* list() const { return list_; }
  // The UDP port discovery asks (QTM's 22226 unless a test points it at an emulated tracker's
  // ephemeral port) and how long it listens for answers.
  void SetDiscoveryPort(std::uint16_t port) { discovery_port_ = port; }
  void SetDiscoveryWaitMs(int wait_ms) { discovery_wait_ms_ = wait_ms; }
  // Start the searches (the buttons do this); each returns its job.
  BackgroundJob* FindTrackers();
  BackgroundJob* ListUsb();
  // Lists the audio inputs of `server` ("" = the user's PulseAudio server).
  BackgroundJob* ListAudio(const QString& server = {});

  // Item data: the URL an entry stands for (empty for the "nothing found" lines) and its kind.
  static constexpr int kUrlRole = Qt::UserRole;
  static constexpr int kKindRole = Qt::UserRole + 1;
  // The PulseAudio server the "Audio inputs" button asks (the panel's server field).
  void SetAudioServer(const QString& server) { audio_server_ = server; }

 signals:
  void SourceChosen(const QString& url);
  void AudioSourceChosen(const QString& url);

 private:
  enum Kind { kTracker = 1, kUsb = 2, kAudio = 3 };
  // Replaces the entries of `kind` with `items` (label, URL) or, when empty, with `nothing`.
  void ShowEntries(Kind kind, const QList<QPair<QString, QString>>& items, const QString& nothing);
  void Choose(QListWidgetItem* item);

  QPushButton *find_trackers_, *list_usb_, *list_audio_;
  QListWidget* list_;
  std::uint16_t discovery_port_;
  int discovery_wait_ms_ = 1000;
  QString audio_server_;
};

}  // namespace facecap::viewer
