#include "perception/prepare_dataset.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "text/paraphrase.h"

namespace slv {
namespace {

// An RGB image into channels-first [3, S, S] at [low, high].
Tensor channels_first(const Image& image, const Normalisation& n) {
  const Index s = image.width, pixels = Index(image.width) * image.height;
  Tensor t(Shape{3, Index(image.height), s});
  const float scale = (n.high - n.low) / 255.0f;
  for (Index i = 0; i < pixels; ++i)
    for (Index c = 0; c < 3; ++c)
      t.data[c * pixels + i] = n.low + scale * image.rgb[size_t(3 * i + c)];
  return t;
}

// The task of a recorded episode, as the paraphrase grammar knows it.
InstructionMeaning meaning_of(const nlohmann::json& episode, const std::string& where) {
  const auto text = [&](const char* key) {
    const auto it = episode.find(key);
    if (it == episode.end() || !it->is_string())
      throw std::runtime_error(where + ": the episode has no \"" + key + "\"");
    return it->get<std::string>();
  };
  const std::string task = text("task");
  InstructionMeaning m;
  if (task == "lift") {
    m = {InstructionTask::Lift, text("cube"), ""};
  } else if (task == "roll") {
    m = {InstructionTask::Roll, text("cube"), ""};
  } else if (task == "stack") {
    m = {InstructionTask::Stack, text("cube"), text("base")};
  } else {
    throw std::runtime_error(where + ": unknown task \"" + task + "\"");
  }
  return m;
}

}  // namespace

ModelImages model_images(const MaskPrediction& p, const Normalisation& n) {
  return {channels_first(p.image, n), channels_first(p.masked_b, n), channels_first(p.masked_c, n)};
}

Normalisation demonstration_normalisation(const DemonstrationSet& set) {
  const size_t joints = set.joint_names.size();
  std::vector<double> lo(joints, std::numeric_limits<double>::infinity());
  std::vector<double> hi(joints, -std::numeric_limits<double>::infinity());
  for (const Demonstration& d : set.sequences) {
    for (Index k = 0; k < Index(d.joints.data.size()); ++k) {
      const size_t j = size_t(k) % joints;
      lo[j] = std::min(lo[j], double(d.joints.data[k]));
      hi[j] = std::max(hi[j], double(d.joints.data[k]));
    }
  }
  Normalisation n;
  for (size_t j = 0; j < joints; ++j) {
    const double margin = kRecordedRangeMargin * (hi[j] - lo[j]);
    double a = std::max(set.joint_lower[j], lo[j] - margin);
    double b = std::min(set.joint_upper[j], hi[j] + margin);
    if (!(b - a > 1e-6 * (set.joint_upper[j] - set.joint_lower[j]))) {
      a = set.joint_lower[j];  // a joint that never moved (or no frames): its whole range
      b = set.joint_upper[j];
    }
    n.joint_min.push_back(float(a));
    n.joint_max.push_back(float(b));
  }
  return n;
}

std::vector<DatasetSequence> prepare_dataset(const DemonstrationSet& set, const MaskOptions& masks,
                                             PrepareReport* report) {
  const Normalisation n = demonstration_normalisation(set);
  const Index size = masks.image_size, joints = Index(set.joint_names.size());
  std::vector<DatasetSequence> out;
  PrepareReport r;
  for (const Demonstration& d : set.sequences) {
    const InstructionMeaning meaning = meaning_of(d.episode, d.file);
    const Index frames = d.images.shape[0];
    DatasetSequence s;
    for (Tensor* t : {&s.images, &s.masks_b, &s.masks_c}) *t = Tensor(Shape{frames, 3, size, size});
    s.joints = Tensor(Shape{frames, joints});
    const Index out_values = 3 * size * size;
    for (Index f = 0; f < frames; ++f) {
      const MaskPrediction p = predict_masks(tensor_frame(d.images, f), d.instruction, masks);
      r.rules[p.rule] += 1;
      const ModelImages m = model_images(p, n);
      s.images.data.segment(f * out_values, out_values) = m.image.data;
      s.masks_b.data.segment(f * out_values, out_values) = m.masked_b.data;
      s.masks_c.data.segment(f * out_values, out_values) = m.masked_c.data;
      for (Index j = 0; j < joints; ++j)
        s.joints.data[f * joints + j] =
            float(n.normalise_joint(size_t(j), d.joints.data[f * joints + j]));
    }
    for (const Paraphrase& p : generate_paraphrases(meaning, ParaphraseSplit::Train))
      s.instructions.push_back(p.text);
    s.task = d.instruction;
    r.frames += int(frames);
    r.sequences += 1;
    out.push_back(std::move(s));
  }
  if (report) *report = r;
  return out;
}

}  // namespace slv
