#pragma once
// The evaluation report: PNG plots and one self-contained report.html (inline CSS, every plot
// embedded as a base64 data URI, no external resources) that can be mailed or archived alone.
//
// Files written into `dir` (created when missing; emotion names outside [A-Za-z0-9_-] become '_'):
//   report.html                    summary table (RMSE FAPU, lip RMSE mm, mean component r per
//                                  emotion × method), improvement of cohen-massaro over each
//                                  baseline, training summary per model, recognisability
//                                  confusion matrices (recorded and synthesised, all emotions and
//                                  the paper's four) with Wilson intervals beside the paper's
//                                  human rates, all plots
//   rmse_by_method.png             bar chart, RMSE (FAPU) per emotion and method
//   recognition_confusion.png      confusion heatmap of the syntheses, all emotions (only when
//                                  evaluation.recognition is set)
//   recognition_recorded.png       the same for the recorded utterances (leave-one-sentence-out)
//   <emotion>_training.png         per component: train and held-out RMSE per iteration, the
//                                  kept (best held-out) iteration marked
//   <emotion>_variance.png         cumulative explained variance, 99 % line and K marked
//   <emotion>_trajectories.png     measured, predicted and baseline FAPs of the example utterances
// A plot is left out (and not referenced) when its data is empty. The report is XHTML-compatible
// (every element closed, no named entities beyond the XML ones), so XML tools can read it.
#include <filesystem>
#include <string>
#include <vector>

#include "training/evaluation.h"
#include "training/model.h"

namespace facecap::train {

// The human recognition rates of Beskow & Nordenberg's listening test with neutral audio, in %
// (happy 73, angry 60, sad 40); -1 for emotions the paper does not report.
double PaperHumanRecognitionPercent(const std::string& emotion);

// Writes the report and plots (each file atomically; the folder is synced once at the end).
// `models` supply the training summary; they are matched to evaluated emotions by name, and
// models without an evaluation are still listed. Throws Error when `evaluation` has no emotions,
// IoError when `dir` cannot be created or a file cannot be written.
void WriteReport(const Evaluation& evaluation, const std::vector<Model>& models, const std::filesystem::path& dir);

}  // namespace facecap::train
