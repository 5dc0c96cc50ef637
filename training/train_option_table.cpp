#include "training/train_option_table.h"

#include "core/articulation/cohen_massaro.h"

namespace facecap::train {
namespace {

using core::OptionTable;

OptionTable<PcaOptions> PcaTable() {
  OptionTable<PcaOptions> t;
  t.Add("components", &PcaOptions::components, "--components", "PCA components per emotion (K), unless variance is set")
      .AtLeast(1);
  t.Add("variance", &PcaOptions::variance, "--variance",
        "Instead of a fixed K: the smallest K whose explained share reaches this, e.g. 0.99")
      .Above(0).AtMost(1).Unset("K = components");
  return t;
}

OptionTable<FitOptions> FitTable() {
  OptionTable<FitOptions> t;
  t.AddEnum("method", &FitOptions::method, "--fit-method",
            "Levenberg-Marquardt through Ceres, the same with the targets eliminated from each step in facecap's "
            "own loop (Schur complement, one evaluation per step), the paper's quasi-Newton (BFGS) on the same "
            "objective, or variable projection (Levenberg-Marquardt on the dominance only, targets solved for at "
            "every step)",
            {{"levenberg-marquardt", FitOptions::Method::kLevenbergMarquardt},
             {"levenberg-marquardt-schur", FitOptions::Method::kLevenbergMarquardtSchur},
             {"quasi-newton", FitOptions::Method::kQuasiNewton},
             {"variable-projection", FitOptions::Method::kVariableProjection}});
  t.Add("max_iterations", &FitOptions::max_iterations, "--max-iterations", "Solver iterations per component")
      .AtLeast(1);
  t.Add("patience", &FitOptions::patience, "--patience",
        "Early stopping: successful iterations without a held-out improvement")
      .AtLeast(1);
  t.Add("initial_rate", &FitOptions::initial_rate, "--initial-rate",
        "Dominance rates theta = phi at the start (with alpha = 1: dominance about 1/e at 33 ms)")
      .Unit("1/s").Above(0);
  t.Add("initial_alpha", &FitOptions::initial_alpha, "--initial-alpha", "Dominance exponent alpha at the start")
      .AtLeast(core::kMinDominanceAlpha).AtMost(core::kMaxDominanceAlpha);
  t.Add("prior_weight", &FitOptions::prior_weight, "--prior-weight",
        "Weight of the weak priors towards the initial values (fix A's scale, keep rare classes in shape)")
      .AtLeast(0);
  t.Add("function_tolerance", &FitOptions::function_tolerance, "--function-tolerance",
        "The solver stops when the cost changes by less than this share")
      .Above(0);
  t.Add("max_reach_s", &FitOptions::max_reach_s, "--max-reach",
        "Longest dominance reach: each class's dominance must fall by e^-12 within this distance of its "
        "segment centre (a lower bound on theta and phi, exact at alpha = 0.5; 0 = unbounded)")
      .Unit("s").AtLeast(0);
  return t;
}

OptionTable<TrainOptions> BuildTable() {
  OptionTable<TrainOptions> t("train");
  t.Add("emotions", &TrainOptions::emotions, "--emotions", "Emotions to train (empty = every emotion of the corpus)");
  t.Add("validation_share", &TrainOptions::validation_share, "--validation-share",
        "Share of each emotion's training sentences held out for early stopping (at least one sentence)")
      .Above(0).AtMost(0.5);
  t.Add("seed", &TrainOptions::seed, "--seed", "Seed of the validation split");
  t.Add("threads", &TrainOptions::threads, "--threads", "Worker threads (0 = every core)").AtLeast(0);
  t.Add("frame_stride", &TrainOptions::frame_stride, "--frame-stride",
        "Fit on every n-th usable training frame (validation always uses every frame; 1 = all)")
      .AtLeast(1);
  t.Add("remove_utterance_offsets", &TrainOptions::remove_utterance_offsets, "--remove-utterance-offsets",
        "Fit on training utterances with each one's own per-FAP mean replaced by its emotion's mean (per-take "
        "offsets no label-driven model can predict; docs/model.md)");
  t.Nest("pca", &TrainOptions::pca, PcaTable());
  t.Nest("fit", &TrainOptions::fit, FitTable());
  return t;
}

}  // namespace

const core::OptionTable<TrainOptions>& TrainOptionTable() {
  static const OptionTable<TrainOptions> table = BuildTable();
  return table;
}

}  // namespace facecap::train
