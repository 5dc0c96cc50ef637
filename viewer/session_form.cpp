#include "viewer/session_form.h"

#include <QCheckBox>
#include <QDate>
#include <QDateEdit>
#include <QGridLayout>
#include <QLabel>

namespace facecap::viewer {

EmotionChecks::EmotionChecks(QWidget* parent) : QWidget(parent) {
  auto* grid = new QGridLayout(this);
  grid->setContentsMargins(0, 0, 0, 0);
  for (std::size_t i = 0; i < core::kAllEmotions.size(); ++i) {
    const QString name = core::ToString(core::kAllEmotions[i]);
    boxes_[i] = new QCheckBox(name, this);
    boxes_[i]->setObjectName("emotion_" + name);
    boxes_[i]->setChecked(true);
    grid->addWidget(boxes_[i], static_cast<int>(i / 4), static_cast<int>(i % 4));
  }
}

QCheckBox* EmotionChecks::box(core::Emotion emotion) const {
  for (std::size_t i = 0; i < core::kAllEmotions.size(); ++i)
    if (core::kAllEmotions[i] == emotion) return boxes_[i];
  return nullptr;
}

std::vector<std::string> EmotionChecks::Checked() const {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < core::kAllEmotions.size(); ++i)
    if (boxes_[i]->isChecked()) names.emplace_back(core::ToString(core::kAllEmotions[i]));
  return names;
}

QLabel* MakeErrorLabel(QWidget* parent) {
  auto* label = new QLabel(parent);
  label->setObjectName("error");
  label->setWordWrap(true);
  label->setStyleSheet("color: #c0392b;");
  label->setTextInteractionFlags(Qt::TextSelectableByMouse);
  return label;
}

QDateEdit* MakeSessionDateEdit(const std::string& iso_date, QWidget* parent) {
  auto* edit = new QDateEdit(parent);
  edit->setObjectName("date");
  edit->setDisplayFormat("yyyy-MM-dd");
  edit->setCalendarPopup(true);
  const QDate date = QDate::fromString(QString::fromStdString(iso_date), Qt::ISODate);
  edit->setDate(date.isValid() ? date : QDate::currentDate());
  return edit;
}

std::string SessionDate(const QDateEdit* edit) { return edit->date().toString(Qt::ISODate).toStdString(); }

}  // namespace facecap::viewer
