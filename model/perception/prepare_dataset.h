// Data preparation: recorded demonstrations (train/demonstrations.h) into the training tensors of
// joint training (train/dataset.h), with the masks of the mask predictor. The server turns a
// camera image into model inputs with the same model_images(), so training and serving see the
// same masks and the same normalisation.
//
// Per sequence: every frame's image and masked images [T, 3, S, S] and the joints [T, J], all
// mapped to [low, high] (images from 0..255, joints from demonstration_normalisation); the masks
// come from the recorded instruction, and the instructions of the prepared sequence are the
// training paraphrases of its task (text/paraphrase.h), one of which each training step draws.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

#include "bundle/bundle.h"
#include "perception/mask_predictor.h"
#include "train/dataset.h"
#include "train/demonstrations.h"

namespace slv {

// The model's three image inputs from one prediction, each [3, S, S] in [low, high].
struct ModelImages {
  Tensor image, masked_b, masked_c;
};
ModelImages model_images(const MaskPrediction& prediction, const Normalisation& normalisation);

struct PrepareReport {
  int sequences = 0, frames = 0;
  std::map<MaskRule, int> rules;  // frames per mask rule
};

// The normalisation of a demonstration set, to [0.1, 0.9]: per joint the range the recordings
// cover, widened by kRecordedRangeMargin of its width on each side and kept within the joint's
// limits (the manifest's ranges); a joint that never moves keeps its limits. As SARNN's min-max
// over the data: over the Panda's limits the arm's motion would fill a tenth of the normalised
// range (the wrist's 0.5 rad of 5.8), and a joint error the training loss calls small would miss a
// cube. The margin leaves room for the test range's positions and for a policy that overshoots.
inline constexpr double kRecordedRangeMargin = 0.2;
Normalisation demonstration_normalisation(const DemonstrationSet& set);

// Throws std::runtime_error naming the sequence for an episode without a task the paraphrase
// grammar knows, or images that do not fit the mask options.
std::vector<DatasetSequence> prepare_dataset(const DemonstrationSet& set, const MaskOptions& masks,
                                             PrepareReport* report = nullptr);

}  // namespace slv
