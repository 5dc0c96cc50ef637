// The recording panel's sources and session creation through the real widgets: QTM discovery finds
// an in-process emulated tracker (answering on an ephemeral UDP port, never QTM's 22226) and a
// click fills the URL; the USB list is what libusb enumerates; driving the tracker as master
// starts and stops its capture around a 2 s take that lands in the catalog; a refused start says
// why and records nothing; File ▸ New session's library call makes a session `acq::Catalog` opens
// with 0 takes, that `facecap record --session` records into, and refuses bad folders without
// touching them; the New session dialog writes the details it was given (name, actor, date,
// layout, emotions, a copied prompt list) and shows a bad prompt list, an empty name or a refused
// folder in place, writing nothing.
#include <sys/socket.h>
#include <netinet/in.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <QAction>
#include <QCheckBox>
#include <QComboBox>
#include <QDateEdit>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QMenu>
#include <QMenuBar>
#include <QProcess>
#include <QPushButton>
#include <QSignalSpy>
#include <QTest>

#include "acquisition/catalog/catalog.h"
#include "acquisition/catalog/session_folder.h"
#include "acquisition/qtm/qtm_client.h"
#include "acquisition/qtm/tracker_server.h"
#include "acquisition/recorder/recorder.h"
#include "acquisition/usb/libusb_transport.h"
#include "core/session.h"
#include "core/speech/prompts.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/new_session_dialog.h"
#include "viewer/recording_panel.h"
#include "viewer/session_browser.h"
#include "viewer/source_finder.h"
#include "viewer/studio_context.h"
#include "viewer/takes_table_model.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

// Items of the finder's list whose URL starts with `scheme` (or the explanation lines when empty).
QList<QListWidgetItem*> Entries(QListWidget* list, const QString& scheme) {
  QList<QListWidgetItem*> items;
  for (int i = 0; i < list->count(); ++i) {
    const QString url = list->item(i)->data(SourceFinder::kUrlRole).toString();
    if (scheme.isEmpty() ? url.isEmpty() : url.startsWith(scheme)) items << list->item(i);
  }
  return items;
}

void ClickItem(QListWidget* list, QListWidgetItem* item) {
  list->scrollToItem(item);
  QTest::mouseClick(list->viewport(), Qt::LeftButton, {}, list->visualItemRect(item).center());
}

// A UDP port nothing listens on: bound, read and closed again.
std::uint16_t UnusedUdpPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address));
  socklen_t len = sizeof(address);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &len);
  ::close(fd);
  return ntohs(address.sin_port);
}

TEST(StudioRecording, FindTrackersListsTheEmulatedTrackerAndAClickFillsTheUrl) {
  TempDir dir;
  const fs::path source = SimulateSession(dir / "source", 1, {Emotion::kNeutral}, 61);
  acq::qtm::EmulatedTrackerOptions options;
  options.port = 0;
  options.discovery = true;
  options.discovery_port = 0;  // ephemeral: a real QTM or tracker-sim may hold 22226
  options.host_name = "studio-test";
  acq::qtm::EmulatedTracker tracker(acq::qtm::EmulatedTracker::LoadSessionTakes(source), options);
  tracker.Start();
  ASSERT_GT(tracker.discovery_port(), 0);

  auto window = ShownWindow();
  window->ShowPanel("recording");
  RecordingPanel* panel = window->recording();
  SourceFinder* finder = panel->source_finder();
  finder->SetDiscoveryPort(tracker.discovery_port());
  finder->SetDiscoveryWaitMs(400);
  auto* find = finder->findChild<QPushButton*>("find_trackers");
  ASSERT_TRUE(find);
  QListWidget* list = finder->list();
  QTest::mouseClick(find, Qt::LeftButton);
  // The click returned while the 400 ms search was still going: it runs on a worker thread, not
  // on the UI thread (how long the UI thread stalls is bench_studio_stalls' figure).
  EXPECT_FALSE(find->isEnabled());
  ASSERT_TRUE(WaitUntil([&] { return find->isEnabled(); }, 10000));
  const auto trackers = Entries(list, "qtm://");
  ASSERT_EQ(trackers.size(), 1) << list->count() << " entries";
  const QString url = QString("qtm://127.0.0.1:%1").arg(tracker.port());
  EXPECT_EQ(trackers[0]->data(SourceFinder::kUrlRole).toString(), url);
  EXPECT_TRUE(trackers[0]->text().contains("studio-test, QTM")) << trackers[0]->text().toStdString();
  EXPECT_TRUE(trackers[0]->text().contains(QString("127.0.0.1:%1").arg(tracker.port())));
  panel->url_box()->setEditText("replay:///elsewhere.c3d");
  ClickItem(list, trackers[0]);
  EXPECT_EQ(panel->url_box()->currentText(), url);

  // Nobody answering: one explanation line, not clickable into the URL, and the old tracker gone.
  finder->SetDiscoveryPort(UnusedUdpPort());
  QTest::mouseClick(find, Qt::LeftButton);
  ASSERT_TRUE(WaitUntil([&] { return find->isEnabled() && Entries(list, "qtm://").isEmpty(); }, 10000));
  const auto notes = Entries(list, "");
  ASSERT_EQ(notes.size(), 1);
  EXPECT_TRUE(notes[0]->text().startsWith("no QTM tracker answered discovery")) << notes[0]->text().toStdString();
  panel->url_box()->setEditText(url);
  ClickItem(list, notes[0]);
  EXPECT_EQ(panel->url_box()->currentText(), url);
  tracker.Stop();
}

TEST(StudioRecording, UsbDevicesAreWhatLibusbEnumerates) {
  auto window = ShownWindow();
  window->ShowPanel("recording");
  RecordingPanel* panel = window->recording();
  SourceFinder* finder = panel->source_finder();
  auto* usb = finder->findChild<QPushButton*>("list_usb");
  ASSERT_TRUE(usb);
  std::string error;
  const auto devices = acq::ListUsbDevices(&error);
  QTest::mouseClick(usb, Qt::LeftButton);
  ASSERT_TRUE(WaitUntil([&] { return usb->isEnabled() && finder->list()->count() > 0; }, 10000));
  const auto listed = Entries(finder->list(), "usb://");
  std::printf("libusb: %zu device(s)%s; listed %lld\n", devices.size(), error.empty() ? "" : (" — " + error).c_str(),
              static_cast<long long>(listed.size()));
  ASSERT_EQ(static_cast<std::size_t>(listed.size()), devices.size());
  if (devices.empty()) {
    const auto notes = Entries(finder->list(), "");
    ASSERT_EQ(notes.size(), 1);
    EXPECT_TRUE(notes[0]->text().startsWith("no USB devices found")) << notes[0]->text().toStdString();
  } else {
    char expected[32];
    std::snprintf(expected, sizeof(expected), "usb://%04x:%04x", devices[0].vendor_id, devices[0].product_id);
    EXPECT_EQ(listed[0]->data(SourceFinder::kUrlRole).toString(), QString(expected));
    ClickItem(finder->list(), listed[0]);
    EXPECT_EQ(panel->url_box()->currentText(), QString(expected));
  }
}

TEST(StudioRecording, NewSessionMakesAnEmptyCatalogAndRefusesBadFolders) {
  TempDir dir;
  auto window = ShownWindow();
  StudioContext* context = window->context();
  // The menu entry and the browser's button exist (their dialogs are not driven here).
  bool menu_entry = false;
  for (QMenu* menu : window->menuBar()->findChildren<QMenu*>())
    for (QAction* action : menu->actions()) menu_entry |= action->text() == "&New session…";
  EXPECT_TRUE(menu_entry);
  EXPECT_TRUE(window->browser()->findChild<QPushButton*>("new_session"));

  const fs::path session = dir / "studio" / "actor01";  // the parent is missing too
  ASSERT_TRUE(context->CreateSession(session, acq::DefaultSessionInfo(session))) << TakeRecentErrors().join("; ").toStdString();
  ASSERT_TRUE(context->session());
  EXPECT_EQ(fs::canonical(context->session()->dir()), fs::canonical(session));
  EXPECT_EQ(acq::Catalog::Open(session).Takes().size(), 0u);
  EXPECT_TRUE(fs::is_directory(session / "takes"));
  EXPECT_TRUE(fs::exists(session / acq::kCatalogFileName));
  const core::SessionInfo info = core::SessionInfo::Load(session / "session.json");
  EXPECT_EQ(info.name, "actor01");
  EXPECT_EQ(info.marker_layout, "paper29");
  EXPECT_EQ(info.emotions.size(), 7u);
  EXPECT_EQ(window->browser()->model()->rowCount(), 0);
  EXPECT_TRUE(TakeRecentErrors().isEmpty());
  // What `facecap record --session` does first on a session: nothing to recover, nothing failed.
  const acq::RecoverySummary recovered = acq::RecoverSession(session);
  EXPECT_TRUE(recovered.takes.empty());
  EXPECT_TRUE(recovered.failures.empty());
  // And the CLI itself records into it (a simulated take replayed 4× real time, 0.5 s of it).
  const fs::path source = SimulateSession(dir / "source", 1, {Emotion::kNeutral}, 67);
  QProcess record;
  record.start(QString::fromStdString((fs::path(FACECAP_BINARY_DIR) / "bin" / "facecap").string()),
               {"record", "--source", QString::fromStdString("replay://" + (source / "takes" / "s001-neutral-1" / "markers.c3d").string() + "?speed=4"),
                "--session", QString::fromStdString(session.string()), "--emotion", "neutral", "--sentence", "s001",
                "--duration", "0.5", "--quiet"});
  ASSERT_TRUE(record.waitForFinished(60000));
  EXPECT_EQ(record.exitCode(), 0) << record.readAllStandardError().toStdString();
  const auto recorded = acq::Catalog::Open(session).Takes();
  ASSERT_EQ(recorded.size(), 1u);
  EXPECT_EQ(recorded[0].id, "s001-neutral-1");
  EXPECT_NEAR(static_cast<double>(recorded[0].frames), 30.0, 2.0);
  ASSERT_TRUE(context->OpenSession(session));  // the studio opens what the CLI recorded
  EXPECT_EQ(window->browser()->model()->rowCount(), 1);

  // A non-empty folder that is not a session: refused, left as it was, the session stays open.
  fs::create_directories(dir / "photos");
  std::ofstream(dir / "photos" / "keep.txt") << "mine";
  EXPECT_FALSE(context->CreateSession(dir / "photos", acq::DefaultSessionInfo(dir / "photos")));
  QStringList errors = TakeRecentErrors();
  ASSERT_EQ(errors.size(), 1);
  EXPECT_TRUE(errors[0].contains("not empty and not a session")) << errors[0].toStdString();
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir / "photos")) ++entries;
  EXPECT_EQ(entries, 1);
  EXPECT_EQ(fs::canonical(context->session()->dir()), fs::canonical(session));
  // An existing session is not created again (File ▸ Open session… opens it).
  EXPECT_FALSE(context->CreateSession(session, acq::DefaultSessionInfo(session)));
  errors = TakeRecentErrors();
  ASSERT_EQ(errors.size(), 1);
  EXPECT_TRUE(errors[0].contains("already a session")) << errors[0].toStdString();
  // A place that cannot hold a folder (under a file) and, when not root, an unwritable folder.
  EXPECT_FALSE(context->CreateSession(dir / "photos" / "keep.txt" / "session", acq::DefaultSessionInfo(dir / "x")));
  errors = TakeRecentErrors();
  ASSERT_EQ(errors.size(), 1);
  EXPECT_TRUE(errors[0].contains("is not a folder")) << errors[0].toStdString();
  if (::geteuid() != 0) {
    fs::create_directories(dir / "locked");
    fs::permissions(dir / "locked", fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_FALSE(context->CreateSession(dir / "locked" / "a" / "b", acq::DefaultSessionInfo(dir / "x")));
    errors = TakeRecentErrors();
    ASSERT_EQ(errors.size(), 1);
    EXPECT_TRUE(errors[0].contains("not writable")) << errors[0].toStdString();
    EXPECT_FALSE(fs::exists(dir / "locked" / "a"));
    fs::permissions(dir / "locked", fs::perms::owner_all);
  }
}

// Files and folders directly in `dir` (to show a refusal wrote nothing).
int EntriesIn(const fs::path& dir) {
  int entries = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++entries;
  return entries;
}

TEST(StudioRecording, NewSessionDialogWritesTheDetailsAndCopiesThePromptList) {
  TempDir dir;
  auto window = ShownWindow();
  StudioContext* context = window->context();
  // A prompt list as a user writes one: a comment, a blank line, Swedish text, CRLF line ends.
  const fs::path source_prompts = dir / "lists" / "anna.tsv";
  fs::create_directories(source_prompts.parent_path());
  std::ofstream(source_prompts, std::ios::binary) << "# Annas meningar\r\n\r\np01\tHej på dig.\r\n"
                                                     "p02\tSjön är blå i dag.\r\np03\tVi åker till Göteborg.\r\n";
  const std::vector<core::Prompt> expected_prompts = core::LoadPrompts(source_prompts);
  ASSERT_EQ(expected_prompts.size(), 3u);

  const fs::path session = dir / "studio" / "anna-day1";  // the parent is missing too
  NewSessionDialog dialog(context, window.get());
  // Defaults: today, paper29, all seven emotions, no prompt list; the name follows the folder.
  EXPECT_EQ(dialog.date_edit()->date(), QDate::currentDate());
  EXPECT_EQ(dialog.layout_box()->currentText(), "paper29");
  for (Emotion e : core::kAllEmotions) EXPECT_TRUE(dialog.emotion_box(e)->isChecked()) << core::ToString(e);
  EXPECT_TRUE(dialog.prompts_edit()->text().isEmpty());
  dialog.folder_edit()->setText(QString::fromStdString(session.string()));
  EXPECT_EQ(dialog.name_edit()->text(), "anna-day1");

  dialog.name_edit()->setText("Anna, day 1");
  dialog.actor_edit()->setText("anna");
  dialog.date_edit()->setDate(QDate(2026, 3, 14));
  dialog.emotion_box(Emotion::kAngry)->setChecked(false);
  dialog.emotion_box(Emotion::kDisgusted)->setChecked(false);
  dialog.prompts_edit()->setText(QString::fromStdString(source_prompts.string()));
  dialog.accept();
  ASSERT_EQ(dialog.result(), QDialog::Accepted) << dialog.error_text().toStdString();
  EXPECT_TRUE(dialog.error_text().isEmpty());
  EXPECT_TRUE(TakeRecentErrors().isEmpty());

  const core::SessionInfo info = core::SessionInfo::Load(session / "session.json");
  EXPECT_EQ(info.name, "Anna, day 1");
  EXPECT_EQ(info.actor, "anna");
  EXPECT_EQ(info.date, "2026-03-14");
  EXPECT_EQ(info.marker_layout, "paper29");
  std::vector<std::string> expected_emotions;
  for (Emotion e : core::kAllEmotions)
    if (e != Emotion::kAngry && e != Emotion::kDisgusted) expected_emotions.emplace_back(core::ToString(e));
  EXPECT_EQ(info.emotions, expected_emotions);
  ASSERT_EQ(info.prompts, "prompts.tsv");
  const std::vector<core::Prompt> copied = core::LoadPrompts(session / info.prompts);
  ASSERT_EQ(copied.size(), expected_prompts.size());
  for (std::size_t i = 0; i < copied.size(); ++i) {
    EXPECT_EQ(copied[i].id, expected_prompts[i].id);
    EXPECT_EQ(copied[i].text, expected_prompts[i].text);
  }
  // The studio opened it, and the recording panel offers the session's own prompts.
  ASSERT_TRUE(context->session());
  EXPECT_EQ(fs::canonical(context->session()->dir()), fs::canonical(session));
  EXPECT_EQ(acq::Catalog::Open(session).Takes().size(), 0u);
  auto* prompt_box = window->recording()->findChild<QComboBox*>("prompt");
  ASSERT_TRUE(prompt_box);
  ASSERT_EQ(prompt_box->count(), 3);
  EXPECT_TRUE(prompt_box->itemText(1).startsWith("p02")) << prompt_box->itemText(1).toStdString();

  // `facecap record --session` records into it, one of its own prompts.
  const fs::path source = SimulateSession(dir / "source", 1, {Emotion::kHappy}, 73);
  QProcess record;
  record.start(QString::fromStdString((fs::path(FACECAP_BINARY_DIR) / "bin" / "facecap").string()),
               {"record", "--source", QString::fromStdString("replay://" + (source / "takes" / "s001-happy-1" / "markers.c3d").string() + "?speed=4"),
                "--session", QString::fromStdString(session.string()), "--emotion", "happy", "--sentence", "p02",
                "--duration", "0.5", "--quiet"});
  ASSERT_TRUE(record.waitForFinished(60000));
  EXPECT_EQ(record.exitCode(), 0) << record.readAllStandardError().toStdString();
  const auto recorded = acq::Catalog::Open(session).Takes();
  ASSERT_EQ(recorded.size(), 1u);
  EXPECT_EQ(recorded[0].id, "p02-happy-1");
  // The CLI kept the details (it only creates session.json for a folder without one).
  EXPECT_EQ(core::SessionInfo::Load(session / "session.json").actor, "anna");
}

TEST(StudioRecording, NewSessionDialogShowsWhatIsWrongAndWritesNothing) {
  TempDir dir;
  auto window = ShownWindow();
  StudioContext* context = window->context();
  const fs::path bad_prompts = dir / "bad.tsv";
  std::ofstream(bad_prompts) << "# ids and sentences\np01\tEn mening.\np02 utan tabb\n";
  const fs::path target = dir / "new" / "session";

  NewSessionDialog dialog(context, window.get());
  dialog.folder_edit()->setText(QString::fromStdString(target.string()));
  dialog.actor_edit()->setText("bo");
  dialog.prompts_edit()->setText(QString::fromStdString(bad_prompts.string()));
  EXPECT_FALSE(dialog.Validate());
  dialog.accept();
  EXPECT_NE(dialog.result(), QDialog::Accepted);
  // The prompt reader's own message: file and line.
  const QString prompt_error = dialog.error_text();
  std::printf("bad prompt list: %s\n", qUtf8Printable(prompt_error));
  EXPECT_TRUE(prompt_error.contains(QString::fromStdString(bad_prompts.string()) + ":3")) << prompt_error.toStdString();
  EXPECT_TRUE(prompt_error.contains("found no TAB")) << prompt_error.toStdString();
  EXPECT_EQ(dialog.error_label()->text(), prompt_error);
  EXPECT_FALSE(fs::exists(dir / "new"));
  EXPECT_FALSE(context->session());

  // An empty name, the prompt list fixed.
  std::ofstream(bad_prompts) << "p01\tEn mening.\n";
  dialog.name_edit()->setText("");
  dialog.accept();
  EXPECT_NE(dialog.result(), QDialog::Accepted);
  EXPECT_EQ(dialog.error_text(), "The session needs a name.");
  EXPECT_FALSE(fs::exists(dir / "new"));
  // No emotion checked.
  dialog.name_edit()->setText("bo-1");
  for (Emotion e : core::kAllEmotions) dialog.emotion_box(e)->setChecked(false);
  EXPECT_FALSE(dialog.Validate());
  EXPECT_EQ(dialog.error_text(), "Choose at least one emotion to record.");
  dialog.emotion_box(Emotion::kNeutral)->setChecked(true);

  // A folder acq::CreateSession refuses: shown in the dialog (not as an error report), untouched.
  fs::create_directories(dir / "photos");
  std::ofstream(dir / "photos" / "keep.txt") << "mine";
  dialog.folder_edit()->setText(QString::fromStdString((dir / "photos").string()));
  dialog.name_edit()->setText("bo-1");
  dialog.accept();
  EXPECT_NE(dialog.result(), QDialog::Accepted);
  EXPECT_TRUE(dialog.error_text().contains("not empty and not a session")) << dialog.error_text().toStdString();
  EXPECT_EQ(EntriesIn(dir / "photos"), 1);
  EXPECT_TRUE(TakeRecentErrors().isEmpty());
  EXPECT_FALSE(context->session());

  // Fixed: the same dialog then creates the session, the error gone.
  dialog.folder_edit()->setText(QString::fromStdString(target.string()));
  ASSERT_TRUE(dialog.Validate());
  dialog.accept();
  ASSERT_EQ(dialog.result(), QDialog::Accepted) << dialog.error_text().toStdString();
  EXPECT_TRUE(dialog.error_text().isEmpty());
  const core::SessionInfo info = core::SessionInfo::Load(target / "session.json");
  EXPECT_EQ(info.name, "bo-1");
  EXPECT_EQ(info.emotions, std::vector<std::string>{"neutral"});
  EXPECT_EQ(core::LoadPrompts(target / "prompts.tsv").size(), 1u);
  ASSERT_TRUE(context->session());
}

// An emulated tracker that waits for a master's Start, serving one simulated take.
std::unique_ptr<acq::qtm::EmulatedTracker> MasterModeTracker(const fs::path& source) {
  acq::qtm::EmulatedTrackerOptions options;
  options.port = 0;
  options.autostart = false;  // capture only on Start, as QTM with the studio as master
  options.loop = true;
  auto tracker = std::make_unique<acq::qtm::EmulatedTracker>(acq::qtm::EmulatedTracker::LoadSessionTakes(source), options);
  tracker->Start();
  return tracker;
}

TEST(StudioRecording, DrivingTheTrackerAsMasterStartsAndStopsItsCaptureAroundTheTake) {
  TempDir dir;
  const fs::path source = SimulateSession(dir / "source", 1, {Emotion::kHappy}, 71);
  auto tracker = MasterModeTracker(source);
  const double take_s = acq::qtm::EmulatedTracker::LoadSessionTakes(source).front().duration_s();

  auto window = ShownWindow();
  // Recorded into a session the studio created, as File ▸ New session… does.
  const fs::path target = dir / "new-session";
  ASSERT_TRUE(window->context()->CreateSession(target, acq::DefaultSessionInfo(target))) << TakeRecentErrors().join("; ").toStdString();
  window->ShowPanel("recording");
  RecordingPanel* panel = window->recording();
  panel->SetEmotion("happy");
  panel->drive_box()->setChecked(true);
  panel->url_box()->setEditText(QString("qtm://127.0.0.1:%1").arg(tracker->port()));
  QSignalSpy streaming(panel->worker(), &RecordingWorker::Streaming);
  QSignalSpy started(panel->worker(), &RecordingWorker::TakeStarted);
  QSignalSpy finished(panel->worker(), &RecordingWorker::TakeFinished);
  QSignalSpy failed(panel->worker(), &RecordingWorker::TakeFailed);
  ASSERT_TRUE(panel->ConnectSource());
  ASSERT_TRUE(WaitUntil([&] { return streaming.count() > 0; }, 15000)) << TakeRecentErrors().join("; ").toStdString();
  EXPECT_FALSE(tracker->capturing());
  QTest::qWait(300);
  EXPECT_EQ(tracker->frames_served(), 0u);  // nothing captured until we say so

  StallMeter meter;
  QTest::mouseClick(panel->findChild<QPushButton*>("start_take"), Qt::LeftButton);
  ASSERT_TRUE(WaitUntil([&] { return started.count() > 0 || failed.count() > 0; }, 10000));
  ASSERT_EQ(failed.count(), 0) << failed[0][1].toString().toStdString();
  EXPECT_TRUE(WaitUntil([&] { return tracker->capturing(); }, 2000));
  QTest::qWait(2000);
  QTest::mouseClick(panel->findChild<QPushButton*>("stop_take"), Qt::LeftButton);
  ASSERT_TRUE(WaitUntil([&] { return finished.count() > 0; }, 15000)) << TakeRecentErrors().join("; ").toStdString();
  const double worst_ms = meter.worst_ms();
  const bool kept_turning = meter.KeptTurning();
  EXPECT_TRUE(WaitUntil([&] { return !tracker->capturing(); }, 3000));
  const std::vector<std::string> commands = tracker->ControlCommands();
  const std::vector<std::string> expected = {"takecontrol", "new", "start", "takecontrol", "stop"};
  EXPECT_EQ(commands, expected);
  const QString take_id = finished[0][0].toString();
  const qint64 rows = finished[0][1].toLongLong();
  // 2 s at 60 Hz, or the whole take when it is shorter (the tracker ends its capture then).
  const double expected_rows = 60.0 * std::min(2.0, take_s);
  std::printf("driven take %s: %lld rows (take %.2f s, expected ≈ %.0f); commands:", qUtf8Printable(take_id),
              static_cast<long long>(rows), take_s, expected_rows);
  for (const auto& c : commands) std::printf(" %s", c.c_str());
  std::printf("; %llu frames served; longest UI-thread gap %.1f ms\n",
              static_cast<unsigned long long>(tracker->frames_served()), worst_ms);
  // Counted, not clocked: a busy machine may serve fewer frames in the 2 s, never more than the
  // capture served, and not under half of them.
  EXPECT_LE(static_cast<double>(rows), static_cast<double>(tracker->frames_served()));
  EXPECT_GE(static_cast<double>(rows), 0.5 * expected_rows);
  EXPECT_TRUE(kept_turning) << worst_ms << " ms";  // TakeControl/New/Start replies are awaited on the recording thread
  EXPECT_EQ(failed.count(), 0);
  const auto row = acq::Catalog::Open(target).FindTake(take_id.toStdString());
  ASSERT_TRUE(row);
  EXPECT_EQ(row->frames, rows);
  EXPECT_EQ(row->emotion, "happy");
  EXPECT_EQ(acq::Catalog::Open(target).Takes().size(), 1u);
  EXPECT_TRUE(WaitUntil([&] { return window->browser()->model()->FindRow(take_id.toStdString()) >= 0; }, 5000));
  // The recorder saw the capture start the tracker announced.
  bool capture_started = false;
  for (const auto& event : acq::Catalog::Open(target).Events(take_id.toStdString()))
    capture_started |= event.kind == "capture-started";
  EXPECT_TRUE(capture_started);
  panel->DisconnectSource();
  tracker->Stop();
}

TEST(StudioRecording, ARefusedStartShowsWhyAndRecordsNothing) {
  TempDir dir;
  const fs::path source = SimulateSession(dir / "source", 1, {Emotion::kSad}, 91);
  // Another client (e.g. a second studio or QTM's operator) is master: TakeControl is refused.
  auto tracker = MasterModeTracker(source);
  acq::qtm::QtmClientOptions other_options;
  other_options.port = tracker->port();
  acq::qtm::QtmClient other(other_options);
  other.Start();
  ASSERT_TRUE(QTest::qWaitFor([&] { return other.status().state == acq::SourceState::kStreaming; }, 10000));
  ASSERT_TRUE(other.StartCapture());
  auto window = ShownWindow();
  const fs::path target = dir / "target";
  ASSERT_TRUE(window->context()->CreateSession(target, acq::DefaultSessionInfo(target)));
  RecordingPanel* panel = window->recording();
  panel->SetEmotion("sad");
  panel->drive_box()->setChecked(true);
  panel->url_box()->setEditText(QString("qtm://127.0.0.1:%1").arg(tracker->port()));
  QSignalSpy streaming(panel->worker(), &RecordingWorker::Streaming);
  QSignalSpy started(panel->worker(), &RecordingWorker::TakeStarted);
  QSignalSpy failed(panel->worker(), &RecordingWorker::TakeFailed);
  ASSERT_TRUE(panel->ConnectSource());
  ASSERT_TRUE(WaitUntil([&] { return streaming.count() > 0; }, 15000));
  TakeRecentErrors();
  ASSERT_TRUE(panel->StartTake());
  ASSERT_TRUE(WaitUntil([&] { return failed.count() > 0; }, 10000));
  QTest::qWait(300);
  EXPECT_EQ(started.count(), 0);
  EXPECT_FALSE(panel->worker()->recording());
  const QString message = failed[0][1].toString();
  std::printf("refused: %s\n", qUtf8Printable(message));
  EXPECT_TRUE(message.contains("refused to start a capture")) << message.toStdString();
  EXPECT_TRUE(message.contains("Another client is already master")) << message.toStdString();
  const QStringList errors = TakeRecentErrors();
  ASSERT_EQ(errors.size(), 1);
  EXPECT_TRUE(errors[0].contains("Another client is already master"));
  auto* log = panel->findChild<QListWidget*>("recorded_takes");
  ASSERT_GT(log->count(), 0);
  EXPECT_TRUE(log->item(0)->text().contains("failed")) << log->item(0)->text().toStdString();
  // Nothing recorded: no take folder, no catalog row.
  EXPECT_TRUE(fs::is_empty(target / "takes"));
  EXPECT_EQ(acq::Catalog::Open(target).Takes().size(), 0u);
  // The other master's TakeControl, New, Start; then ours, refused, so no New or Start followed.
  const std::vector<std::string> commands = tracker->ControlCommands();
  const std::vector<std::string> expected = {"takecontrol", "new", "start", "takecontrol"};
  EXPECT_EQ(commands, expected);
  panel->DisconnectSource();
  other.Stop();
  tracker->Stop();
}

}  // namespace
}  // namespace facecap::test
