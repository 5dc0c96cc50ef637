// The studio's crash journal of unsaved edits (viewer/edit_journal.h, takes/<id>/studio_unsaved.fcj):
// the file format round-trips bit for bit and drops a torn tail cleanly at every cut; its model of
// the undo stack follows a real QUndoStack through seeded random pushes, undos, redos and saves;
// a real facecap-studio process given edits on its command line and killed with SIGKILL once its
// journal is on disk has those edits offered back when the take is reopened here, and restoring
// gives exactly the samples and labels it had, unsaved and undoable; a journal over files that
// changed since is kept aside and reported, not replayed; a torn last record is dropped.
#include <algorithm>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>
#include <QProcess>
#include <QRegularExpression>
#include <QTest>
#include <QUndoCommand>
#include <QUndoStack>

#include "core/error.h"
#include "core/io/registry.h"
#include "tests/test_support.h"
#include "tests/viewer/viewer_test_support.h"
#include "viewer/cleaning_ops.h"
#include "viewer/cleaning_panel.h"
#include "viewer/edit_journal.h"
#include "viewer/error_report.h"
#include "viewer/main_window.h"
#include "viewer/session_document.h"
#include "viewer/studio_context.h"
#include "viewer/take_trim.h"
#include "viewer/timeline_panel.h"
#include "viewer/unsaved_edits.h"

namespace facecap::test {
namespace {

namespace fs = std::filesystem;
using core::Emotion;
using namespace facecap::viewer;

constexpr const char* kTake = "s001-happy-1";

std::vector<JournalRecord> SampleRecords() {
  std::vector<JournalRecord> records;
  JournalRecord clean;
  clean.type = JournalRecord::Type::kClean;
  clean.unix_ms = 1700000000000;
  records.push_back(clean);
  JournalRecord marker;
  marker.unix_ms = 1700000000001;
  marker.position = 0;
  marker.command.kind = JournalCommand::Kind::kMarkerEdit;
  marker.command.text = "delete LowerLipMid 3–5 · ünïcode";
  for (SampleBlock* block : {&marker.command.before, &marker.command.after}) {
    block->markers = {2, 7};
    block->first = 3;
    block->frames = 3;
    block->positions.resize(3, 6);
    block->flags.resize(3, 2);
  }
  std::mt19937_64 rng = Rng(11);
  std::uniform_real_distribution<float> value(-500.f, 500.f);
  for (Eigen::Index i = 0; i < marker.command.before.positions.size(); ++i) {
    marker.command.before.positions.data()[i] = value(rng);
    marker.command.after.positions.data()[i] = std::numeric_limits<float>::quiet_NaN();
  }
  const std::uint32_t payload_nan = 0x7fc01234;  // a NaN with a payload must come back as it was
  std::memcpy(&marker.command.after.positions(1, 1), &payload_nan, 4);
  marker.command.before.flags.setConstant(1);
  marker.command.after.flags.setZero();
  records.push_back(marker);
  JournalRecord trim;
  trim.unix_ms = 1700000000002;
  trim.position = 1;
  trim.command.kind = JournalCommand::Kind::kTrim;
  trim.command.text = "trim";
  trim.command.trim = {24, 530};
  records.push_back(trim);
  JournalRecord label;
  label.unix_ms = 1700000000003;
  label.position = 2;
  label.in_base = false;
  label.command.kind = JournalCommand::Kind::kLabelEdit;
  label.command.text = "move";
  label.command.label = {LabelEdit::Kind::kBoundary, "phones", 12, 1.2345678901234567, 1.2545678901234567, "", "", "", "", std::nullopt};
  records.push_back(label);
  JournalRecord index;
  index.type = JournalRecord::Type::kIndex;
  index.unix_ms = 1700000000004;
  index.position = 1;
  records.push_back(index);
  return records;
}

TEST(EditJournal, RoundTripIsBitExactAndATornTailIsDroppedAtEveryCut) {
  TempDir dir;
  const fs::path path = dir / kEditJournalFileName;
  const std::vector<BaseFile> base{{"takes/x/markers.c3d", true, 4096, 0xdeadbeef}, {"labels/x.TextGrid", false, 0, 0}};
  const std::vector<JournalRecord> records = SampleRecords();
  {
    auto writer = EditJournalWriter::Create(path, "x", base, {records[0], records[1]});
    EXPECT_TRUE(EditJournalInUse(path));
    for (std::size_t i = 2; i < records.size(); ++i) writer->Append(records[i]);
    EXPECT_EQ(writer->records(), records.size());
  }
  EXPECT_FALSE(EditJournalInUse(path));
  const std::string bytes = ReadText(path);
  const EditJournalContents contents = ParseEditJournal(bytes, "j");
  EXPECT_EQ(contents.take_id, "x");
  EXPECT_EQ(contents.base, base);
  EXPECT_TRUE(contents.stop_reason.empty());
  ASSERT_EQ(contents.records.size(), records.size());
  const auto& before = contents.records[1].command.before;
  const auto& after = contents.records[1].command.after;
  EXPECT_EQ(contents.records[1].command.text, records[1].command.text);
  EXPECT_EQ(before.markers, (std::vector<int>{2, 7}));
  EXPECT_EQ(std::memcmp(before.positions.data(), records[1].command.before.positions.data(), 18 * 4), 0);
  EXPECT_EQ(std::memcmp(after.positions.data(), records[1].command.after.positions.data(), 18 * 4), 0) << "NaN payloads kept";
  EXPECT_EQ(before.flags, records[1].command.before.flags);
  EXPECT_EQ(contents.records[2].command.trim.first, 24);
  EXPECT_EQ(contents.records[2].command.trim.end, 530);
  EXPECT_EQ(contents.records[3].command.label, records[3].command.label);
  EXPECT_EQ(contents.records[4].position, 1);
  EXPECT_EQ(contents.last_unix_ms, 1700000000004);
  const JournalStackState state = contents.State();
  EXPECT_TRUE(state.consistent) << state.problem;
  EXPECT_EQ(state.count, 3);
  EXPECT_EQ(state.index, 1);
  EXPECT_EQ(state.unsaved, 1);

  // Every cut keeps exactly the complete records before it; a cut inside the header is an error.
  std::vector<std::size_t> ends;  // ends[i]: the byte after record i
  for (std::size_t cut = 1; cut <= bytes.size(); ++cut) {
    try {
      if (ParseEditJournal(bytes.substr(0, cut), "j").records.size() > ends.size()) ends.push_back(cut);
    } catch (const FormatError&) {
    }
  }
  ASSERT_EQ(ends.size(), records.size());
  EXPECT_EQ(ends.back(), bytes.size());
  int torn = 0, header_errors = 0;
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    try {
      const EditJournalContents part = ParseEditJournal(bytes.substr(0, cut), "j");
      const auto expected = static_cast<std::size_t>(std::count_if(ends.begin(), ends.end(), [&](std::size_t e) { return e <= cut; }));
      ASSERT_EQ(part.records.size(), expected) << "cut at " << cut;
      EXPECT_EQ(part.stop_reason.empty(), part.valid_bytes == cut) << "cut at " << cut << ": " << part.stop_reason;
      torn += !part.stop_reason.empty();
    } catch (const FormatError&) {
      ++header_errors;
      ASSERT_LT(cut, ends.front()) << "only a cut inside the header is an error";
    }
  }
  EXPECT_GT(torn, 200);
  EXPECT_GT(header_errors, 100);
  // A flipped byte in the third record: the first two stand, the read stops there.
  std::string corrupt = bytes;
  corrupt[ends[2] - 6] ^= 0x40;
  const EditJournalContents damaged = ParseEditJournal(corrupt, "j");
  EXPECT_EQ(damaged.records.size(), 2u);
  EXPECT_NE(damaged.stop_reason.find("checksum mismatch"), std::string::npos) << damaged.stop_reason;
  // A damaged header is an error naming the file.
  corrupt = bytes;
  corrupt[20] ^= 0x01;
  EXPECT_THROW(ParseEditJournal(corrupt, "j"), FormatError);
  EXPECT_THROW(ParseEditJournal("FCEDIT\r\n", "j"), FormatError);
}

class Dummy : public QUndoCommand {
 public:
  void redo() override {}
  void undo() override {}
};

// The journal's model of the stack (what a replay gives) against QUndoStack itself.
TEST(EditJournal, StackModelFollowsQUndoStackThroughPushesUndosAndSaves) {
  std::mt19937_64 rng = Rng(23);
  for (int round = 0; round < 50; ++round) {
    QUndoStack stack;
    JournalStackState model;
    for (int step = 0; step < 40; ++step) {
      JournalRecord record;
      const int op = std::uniform_int_distribution<int>(0, 9)(rng);
      if (op < 4) {
        record.position = stack.index();
        stack.push(new Dummy);
      } else if (op < 8) {
        record.type = JournalRecord::Type::kIndex;
        stack.setIndex(std::uniform_int_distribution<int>(0, stack.count())(rng));
        record.position = stack.index();
      } else {
        record.type = JournalRecord::Type::kClean;
        stack.setClean();
      }
      model.Apply(record);
      ASSERT_TRUE(model.consistent) << model.problem;
      ASSERT_EQ(model.count, stack.count()) << round << "/" << step;
      ASSERT_EQ(model.index, stack.index()) << round << "/" << step;
      ASSERT_EQ(model.clean, stack.cleanIndex()) << round << "/" << step;
      if (stack.cleanIndex() >= 0) {
        ASSERT_EQ(model.unsaved, std::abs(stack.index() - stack.cleanIndex()));
      }
      ASSERT_EQ(model.unsaved == 0, stack.isClean()) << round << "/" << step;
    }
  }
}

// A marker with samples in every frame of [first, last], other than `not_this`.
int PresentMarker(const core::Take& take, std::int64_t first, std::int64_t last, int not_this = -1) {
  for (int m = 0; m < take.marker_count(); ++m) {
    if (m == not_this) continue;
    bool all = true;
    for (std::int64_t f = first; f <= last && all; ++f) all = take.IsPresent(f, m);
    if (all) return m;
  }
  return -1;
}

struct Scenario {
  TempDir dir;
  fs::path session;
  TakeData take;                   // as on disk
  std::optional<TakeLabels> labels;
  int marker = -1, other = -1, boundary = -1;
};

void Prepare(Scenario& s, std::uint64_t salt) {
  s.session = SimulateSession(s.dir / "session", 1, {Emotion::kHappy}, salt);
  auto document = SessionDocument::Open(s.session);
  s.take = LoadTakeData(document->context(), kTake, {.head_frame = false});
  std::string note;
  s.labels = TakeLabels::Load(document->context(), s.take, &note);
  ASSERT_TRUE(s.labels) << note;
  s.marker = PresentMarker(s.take.lab, 40, 70);
  s.other = PresentMarker(s.take.lab, 120, 140, s.marker);  // rows 96–116 after a trim from 24
  ASSERT_GE(s.take.frames(), 200);
  ASSERT_GE(s.marker, 0);
  ASSERT_GE(s.other, 0);
  const auto& phones = s.labels->annotation().FindTier("phones")->intervals;
  for (int k = 0; k + 1 < static_cast<int>(phones.size()) && s.boundary < 0; ++k)
    if (phones[k].end_s - phones[k].start_s > 0.05 && phones[k + 1].end_s - phones[k + 1].start_s > 0.05 &&
        s.labels->ToTake(phones[k].end_s) > 0.2 && s.labels->ToTake(phones[k].end_s) < s.take.lab.duration_s() - 0.2)
      s.boundary = k;
  ASSERT_GE(s.boundary, 0);
}

TEST(CrashJournal, AKilledStudioOffersItsEditsBackAndRestoringGivesTheSameSamples) {
  Scenario s;
  Prepare(s, 401);
  const fs::path take_dir = s.session / "takes" / kTake;
  const fs::path journal = take_dir / kEditJournalFileName;
  const fs::path label_file = s.labels->source().path;
  const std::string labels_before = ReadText(label_file);
  const std::string markers_before = ReadText(take_dir / "markers.c3d");
  const std::string m = s.take.lab.marker_names[s.marker], o = s.take.lab.marker_names[s.other];

  // The studio as a user starts it, given its edits on the command line: a delete, a label
  // boundary moved 15 ms, a trim to frames 24–184 (60 Hz, 30 fps timecode: 24 frames are 12
  // timecode frames), a swap (rows of the trimmed take), and an undo of the swap (so a redo is
  // pending).
  QProcess studio;
  studio.setProcessChannelMode(QProcess::SeparateChannels);
  studio.start(QString::fromStdString((fs::path(FACECAP_BINARY_DIR) / "bin" / "facecap-studio").string()),
               {QString::fromStdString(s.session.string()), "--take", kTake, "--size", "1280x800",
                QString::fromStdString("--edit=delete:" + m + ":40:70"),
                QString("--edit=boundary:phones:%1:0.015").arg(s.boundary), "--edit=trim:24:184",
                QString::fromStdString("--edit=swap:" + m + ":" + o + ":96:116"), "--edit=undo"});
  ASSERT_TRUE(studio.waitForStarted(20000));
  QString out;
  // Waits for the studio to say its edits are journalled and for the file to hold all of them.
  const bool journalled = WaitUntil([&] {
    out += QString::fromUtf8(studio.readAllStandardOutput());
    if (!out.contains("edits journalled") || !fs::exists(journal)) return false;
    const EditJournalContents contents = ReadEditJournal(journal);
    return contents.records.size() == 6 && contents.stop_reason.empty();
  }, 90000);
  ASSERT_TRUE(journalled) << out.toStdString() << QString::fromUtf8(studio.readAllStandardError()).toStdString();
  std::printf("studio said:\n%s", qUtf8Printable(out));
  studio.kill();  // SIGKILL: no destructor, no save, no clean-up
  ASSERT_TRUE(studio.waitForFinished(20000));
  EXPECT_EQ(studio.exitStatus(), QProcess::CrashExit);
  EXPECT_FALSE(EditJournalInUse(journal)) << "the kernel drops a killed studio's lock";
  EXPECT_EQ(ReadText(label_file), labels_before) << "unsaved label edits are not in the label file";
  EXPECT_EQ(ReadText(take_dir / "markers.c3d"), markers_before);
  const EditJournalContents contents = ReadEditJournal(journal);
  const JournalStackState state = contents.State();
  EXPECT_EQ(state.count, 4);
  EXPECT_EQ(state.index, 3);
  EXPECT_EQ(state.unsaved, 3);
  const double moved_s = contents.records[2].command.label.new_s;  // CLEN, delete, boundary, trim, swap, index

  // What the killed studio showed: the delete, the boundary and the trim; the swap undone.
  TakeData deleted = s.take;
  WriteBlock(ComputeDelete(s.take, s.marker, 40, 71), deleted.lab);
  const TakeData trimmed = TrimTakeData(deleted, 24, 185);
  const core::Take& expected = trimmed.lab;
  ASSERT_EQ(expected.frame_count(), 161);

  auto window = ShownWindow();
  MessageBoxAnswerer restore("restore", "restore_offer");
  ASSERT_TRUE(OpenSessionAndTake(*window, s.session, kTake));
  StudioContext* context = window->context();
  ASSERT_TRUE(WaitUntil([&] { return restore.answered() && context->undo_stack()->count() == 4; }))
      << TakeRecentErrors().join("; ").toStdString();
  EXPECT_EQ(restore.object_name(), "restore_offer");
  EXPECT_TRUE(QRegularExpression(R"(^Restore 3 unsaved edits from \d{4}-\d\d-\d\d \d\d:\d\d:\d\d\?$)").match(restore.text()).hasMatch())
      << restore.text().toStdString();
  EXPECT_EQ(restore.buttons(), (QStringList{"Restore", "Discard"}));
  SaveWindowShot(*window, "journal_restored");

  QUndoStack* stack = context->undo_stack();
  EXPECT_EQ(stack->index(), 3);
  EXPECT_EQ(stack->cleanIndex(), 0);
  EXPECT_TRUE(window->isWindowModified());
  EXPECT_EQ(context->unsaved()->unsaved_count(), 3);
  EXPECT_TRUE(SamplesMatch(context->take()->lab, expected));
  ASSERT_TRUE(context->take()->head) << "the head frame, computed before the replay, is trimmed with it";
  EXPECT_EQ(context->take()->head->frame_count(), 161);
  EXPECT_NEAR(context->labels()->source().offset_s, s.labels->source().offset_s + 24 / 60.0 * s.labels->source().scale, 1e-9);
  EXPECT_EQ(context->labels()->annotation().FindTier("phones")->intervals[s.boundary].end_s, moved_s);
  EXPECT_NE(moved_s, s.labels->annotation().FindTier("phones")->intervals[s.boundary].end_s);
  EXPECT_TRUE(stack->redoText().startsWith("swap")) << stack->redoText().toStdString();
  EXPECT_TRUE(EditJournalInUse(journal)) << "the restored edits are journalled again";
  EXPECT_EQ(ReadEditJournal(journal).records.size(), 6u);

  // Still undoable and redoable as before the kill.
  stack->redo();
  core::Take swapped = expected;
  WriteBlock(ComputeSwap(trimmed, s.marker, s.other, 96, 117), swapped);
  EXPECT_TRUE(SamplesMatch(context->take()->lab, swapped));
  EXPECT_EQ(ReadEditJournal(journal).records.size(), 7u);
  stack->setIndex(0);
  EXPECT_TRUE(SamplesMatch(context->take()->lab, s.take.lab));
  EXPECT_EQ(context->labels()->annotation().FindTier("phones")->intervals[s.boundary].end_s,
            s.labels->annotation().FindTier("phones")->intervals[s.boundary].end_s);
  EXPECT_FALSE(window->isWindowModified());
  EXPECT_FALSE(fs::exists(journal)) << "back at the files' state: nothing unsaved, no journal";
}

TEST(CrashJournal, AJournalOverChangedFilesIsKeptAsideAndATornLastRecordIsDropped) {
  Scenario s;
  Prepare(s, 402);
  const fs::path take_dir = s.session / "takes" / kTake;
  const fs::path journal = take_dir / kEditJournalFileName;
  {
    auto window = ShownWindow();
    ASSERT_TRUE(OpenSessionAndTake(*window, s.session, kTake));
    window->context()->SelectMarker(s.marker);
    window->cleaning()->SetRange(40, 71);
    ASSERT_TRUE(window->cleaning()->Delete());
    window->cleaning()->SetRange(120, 141);
    ASSERT_TRUE(window->cleaning()->Swap(s.other));
    std::printf("journal append (write + fdatasync) of the swap: %.2f ms, longest %.2f ms over %lld appends\n",
                window->context()->unsaved()->last_append_ms(), window->context()->unsaved()->max_append_ms(),
                static_cast<long long>(window->context()->unsaved()->appends()));
  }  // the window goes without a save or a discard, as in a crash: the journal stays
  ASSERT_TRUE(fs::exists(journal));
  std::string bytes = ReadText(journal);
  ASSERT_EQ(ReadEditJournal(journal).records.size(), 3u);  // CLEN, delete, swap

  // A kill in the middle of the swap's append: its record is torn and dropped, the delete stays.
  WriteText(journal, bytes.substr(0, bytes.size() - 7));
  core::Take expected = s.take.lab;
  WriteBlock(ComputeDelete(s.take, s.marker, 40, 71), expected);
  {
    auto window = ShownWindow();
    MessageBoxAnswerer restore("restore");
    ASSERT_TRUE(OpenSessionAndTake(*window, s.session, kTake));
    ASSERT_TRUE(WaitUntil([&] { return restore.answered() && window->context()->undo_stack()->count() == 1; }));
    EXPECT_TRUE(restore.text().startsWith("Restore 1 unsaved edit from ")) << restore.text().toStdString();
    EXPECT_TRUE(restore.informative().contains("last record was incomplete and was dropped")) << restore.informative().toStdString();
    EXPECT_TRUE(SamplesMatch(window->context()->take()->lab, expected));
    EXPECT_EQ(ReadEditJournal(journal).stop_reason, "") << "the journal was rewritten without the torn record";
  }
  bytes = ReadText(journal);

  // markers.c3d changed since (prep, another tool): not replayed, kept aside under a new name.
  core::Take changed = io::ReadTake(take_dir / "markers.c3d");
  changed.Position(5, 0).x() += 1.0f;
  io::WriteTake(changed, take_dir / "markers.c3d");
  TakeRecentErrors();
  {
    auto window = ShownWindow();
    ASSERT_TRUE(OpenSessionAndTake(*window, s.session, kTake));
    const QStringList errors = TakeRecentErrors();
    ASSERT_EQ(errors.size(), 1) << errors.join("; ").toStdString();
    EXPECT_TRUE(errors[0].contains("was made over files that have changed since: takes/s001-happy-1/markers.c3d has changed"))
        << errors[0].toStdString();
    EXPECT_EQ(window->context()->undo_stack()->count(), 0);
    EXPECT_FALSE(window->isWindowModified());
  }
  EXPECT_FALSE(fs::exists(journal));
  int aside = 0;
  for (const auto& entry : fs::directory_iterator(take_dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("studio_unsaved.", 0) == 0 && name.size() > 10 && name.substr(name.size() - 10) == ".stale.fcj") {
      ++aside;
      EXPECT_EQ(ReadText(entry.path()), bytes) << "kept aside byte for byte";
    }
  }
  EXPECT_EQ(aside, 1);
}

}  // namespace
}  // namespace facecap::test
