#include "viewer/session_browser.h"

#include <filesystem>

#include <QComboBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QItemSelectionModel>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QTableView>
#include <QVBoxLayout>
#include "core/error.h"
#include "core/take_info.h"
#include "viewer/error_report.h"
#include "viewer/studio_context.h"
#include "viewer/takes_table_model.h"

namespace facecap::viewer {

std::string AcceptedStatus(const std::filesystem::path& take_json) {
  try {
    return core::ProgressStatus(core::TakeInfo::Load(take_json));
  } catch (const Error&) {
    // An unreadable take.json does not stop accepting the take; it keeps the plainest status.
    return "recorded";
  }
}

SessionBrowser::SessionBrowser(StudioContext* context, QWidget* parent)
    : QWidget(parent), context_(context), model_(new TakesTableModel(this)), proxy_(new TakesFilterProxy(this)) {
  setObjectName("session_browser");
  proxy_->setSourceModel(model_);
  auto* open = new QPushButton("Open session…", this);
  auto* create = new QPushButton("New session…", this);
  create->setObjectName("new_session");
  create->setToolTip("Create an empty session folder to record into");
  filter_ = new QLineEdit(this);
  filter_->setObjectName("take_filter");
  filter_->setPlaceholderText("Filter: id, sentence, prompt, notes");
  filter_->setClearButtonEnabled(true);
  status_ = new QComboBox(this);
  status_->setObjectName("status_filter");
  status_->addItem("any status", QString());
  for (const char* s : acq::kTakeStatuses) status_->addItem(s, QString(s));
  emotion_ = new QComboBox(this);
  emotion_->setObjectName("emotion_filter");
  table_ = new QTableView(this);
  table_->setObjectName("takes_table");
  table_->setModel(proxy_);
  table_->setSortingEnabled(true);
  table_->sortByColumn(TakesTableModel::kId, Qt::AscendingOrder);
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::ExtendedSelection);
  table_->setEditTriggers(QAbstractItemView::EditKeyPressed | QAbstractItemView::SelectedClicked);
  table_->verticalHeader()->hide();
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->setAlternatingRowColors(true);
  accept_ = new QPushButton("Accept", this);
  reject_ = new QPushButton("Reject", this);
  accept_->setObjectName("accept_take");
  reject_->setObjectName("reject_take");
  accept_->setToolTip("Undo a rejection: the take returns to the status its history supports");
  summary_ = new QLabel(this);

  auto* top = new QHBoxLayout;
  top->addWidget(open);
  top->addWidget(create);
  top->addWidget(filter_, 1);
  top->addWidget(status_);
  top->addWidget(emotion_);
  auto* bottom = new QHBoxLayout;
  bottom->addWidget(summary_, 1);
  bottom->addWidget(accept_);
  bottom->addWidget(reject_);
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(4, 4, 4, 4);
  layout->addLayout(top);
  layout->addWidget(table_, 1);
  layout->addLayout(bottom);

  connect(open, &QPushButton::clicked, this, &SessionBrowser::OpenSessionRequested);
  connect(create, &QPushButton::clicked, this, &SessionBrowser::NewSessionRequested);
  connect(filter_, &QLineEdit::textChanged, proxy_, &TakesFilterProxy::SetText);
  connect(status_, &QComboBox::currentIndexChanged, this, [this] { proxy_->SetStatus(status_->currentData().toString()); });
  connect(emotion_, &QComboBox::currentIndexChanged, this, [this] { proxy_->SetEmotion(emotion_->currentData().toString()); });
  // A filter hides rows with rowsRemoved: every way the shown rows change updates the count.
  for (auto signal : {&QAbstractItemModel::rowsInserted, &QAbstractItemModel::rowsRemoved})
    connect(proxy_, signal, this, &SessionBrowser::ShowSummary);
  connect(proxy_, &QAbstractItemModel::modelReset, this, &SessionBrowser::ShowSummary);
  connect(proxy_, &QAbstractItemModel::layoutChanged, this, &SessionBrowser::ShowSummary);
  // activated comes with a double-click (or Enter, or a single click where the style says so);
  // doubleClicked as well would open the take twice, and ask twice about unsaved changes.
  connect(table_, &QTableView::activated, this, &SessionBrowser::OpenCurrent);
  connect(accept_, &QPushButton::clicked, this, [this] { SetSelectedStatus(true); });
  connect(reject_, &QPushButton::clicked, this, [this] { SetSelectedStatus(false); });
  connect(model_, &TakesTableModel::NotesEdited, this,
          [this](const QString& id, const QString& notes) { SetNotes(id.toStdString(), notes.toStdString()); });
  connect(context_, &StudioContext::SessionOpened, this, &SessionBrowser::Reload);
  connect(context_, &StudioContext::CatalogChanged, this, &SessionBrowser::Reload);
  // The selection is shared through the context (prep's "Selected takes only").
  connect(table_->selectionModel(), &QItemSelectionModel::selectionChanged, this,
          [this] { context_->SetSelectedTakes(SelectedTakes()); });
}

void SessionBrowser::ShowSummary() {
  summary_->setText(QString("%1 of %2 takes").arg(proxy_->rowCount()).arg(model_->rowCount()));
}

void SessionBrowser::Reload() {
  SessionDocument* session = context_->session();
  if (!session) return;
  // The same session re-read (after prep or a recording) keeps its selected rows.
  const std::vector<std::string> selected = SelectedTakes();
  try {
    model_->SetRows(session->Takes());
  } catch (...) {
    ReportError(this, "Cannot read the catalog", DescribeCurrentException(QString::fromStdString(session->catalog().path().string())));
  }
  const QString current = emotion_->currentData().toString();
  const QSignalBlocker block(emotion_);
  emotion_->clear();
  emotion_->addItem("any emotion", QString());
  QStringList emotions;
  for (int i = 0; i < model_->rowCount(); ++i)
    if (const QString e = QString::fromStdString(model_->row(i).emotion); !emotions.contains(e)) emotions << e;
  emotions.sort();
  for (const QString& e : emotions) emotion_->addItem(e, e);
  emotion_->setCurrentIndex(std::max(0, emotion_->findData(current)));
  table_->resizeColumnsToContents();
  ShowSummary();
  {
    const QSignalBlocker quiet(table_->selectionModel());
    for (const std::string& id : selected)
      if (const int row = model_->FindRow(id); row >= 0)
        if (const QModelIndex index = proxy_->mapFromSource(model_->index(row, 0)); index.isValid())
          table_->selectionModel()->select(index, QItemSelectionModel::Select | QItemSelectionModel::Rows);
  }
  // A model reset clears the selection without selectionChanged.
  context_->SetSelectedTakes(SelectedTakes());
}

bool SessionBrowser::SelectTake(const std::string& take_id) {
  const int row = model_->FindRow(take_id);
  if (row < 0) return false;
  const QModelIndex index = proxy_->mapFromSource(model_->index(row, 0));
  if (!index.isValid()) return false;
  table_->selectRow(index.row());
  table_->scrollTo(index);
  return true;
}

std::vector<std::string> SessionBrowser::SelectedTakes() const {
  std::vector<std::string> ids;
  for (const QModelIndex& index : table_->selectionModel()->selectedRows())
    ids.push_back(model_->row(proxy_->mapToSource(index).row()).id);
  return ids;
}

void SessionBrowser::OpenCurrent() {
  const QModelIndex index = table_->currentIndex();
  if (!index.isValid()) return;
  // Refused (the open take's unsaved changes kept): the open take's row stays selected.
  if (!context_->OpenTake(model_->row(proxy_->mapToSource(index).row()).id) && context_->take()) SelectTake(context_->take()->id);
}

bool SessionBrowser::SetSelectedStatus(bool accept) {
  SessionDocument* session = context_->session();
  if (!session) return false;
  for (const std::string& id : SelectedTakes()) {
    try {
      const std::string status = accept ? AcceptedStatus(session->TakeDir(id) / "take.json") : "rejected";
      session->catalog().SetStatus(id, status);
      if (auto row = session->catalog().FindTake(id)) model_->UpdateRow(*row);
      context_->ShowStatus(QString("%1: %2").arg(QString::fromStdString(id), QString::fromStdString(status)));
    } catch (...) {
      ReportError(this, "Cannot change the take's status", DescribeCurrentException(QString::fromStdString(id)));
      return false;
    }
  }
  return true;
}

bool SessionBrowser::SetNotes(const std::string& take_id, const std::string& notes) {
  SessionDocument* session = context_->session();
  if (!session) return false;
  try {
    session->catalog().SetNotes(take_id, notes);
    if (auto row = session->catalog().FindTake(take_id)) model_->UpdateRow(*row);
    return true;
  } catch (...) {
    ReportError(this, "Cannot save the notes", DescribeCurrentException(QString::fromStdString(take_id)));
    return false;
  }
}

}  // namespace facecap::viewer
