// Options of the masks step: where plant masks come from and how the automatic segmentation
// decides. Declared once in one OptionTable (core/util/options.h): IsValid, ToJson,
// UpdateFromJson and the CLI flags (`--segmentation`, `--masks`, …) all come from it.
#pragma once

#include <filesystem>
#include <string>

#include "core/util/json.h"
#include "core/util/options.h"

namespace plantnerf::masks {

// Every field has its default in the comment.
struct MaskOptions {
  // "auto": the dataset's own masks where it has them, automatic segmentation for every other
  // frame; "given": the dataset's masks (an error when it has none; frames without one are
  // segmented automatically, with a warning); "none": no masks ("auto").
  std::string segmentation = "auto";
  // A folder of masks named after the frames (<stem>.png, any image extension, or COLMAP's
  // <image name>.png; non-zero = plant); it overrides the dataset's own masks. Empty: none ("").
  std::filesystem::path masks_dir;
  // Automatic method: "best" (the border-colour model on a plain backdrop, else the colour
  // index, else the border model when the colour index finds no plausible plant), "exg" (2g − r − b), "exg_exr" (ExG − ExR = 3g − 2.4r − b) or
  // "border" (distance to the image border's median colour), each thresholded by Otsu ("best").
  std::string method = "best";
  // A frame whose automatic mask covers less than this fraction has no plant (0.001); a dataset
  // where every frame does gets no masks ("no plant found").
  double min_plant_fraction = 0.001;
  // An automatic mask covering more than this fraction is implausible (0.6): in an orbit capture
  // the plant leaves room around it (a border model that took ROMI's dark cloth for the plant,
  // beside the letterbox bands of the real scan, covers 0.75).
  double max_plant_fraction = 0.6;
  // The colour index counts only when the plant class's mean index exceeds the background's by
  // this much (normalised rgb units, 0.05); below it the index separates nothing.
  double min_index_contrast = 0.05;
  // The colour index counts only when the plant class's mean index exceeds a grey pixel's by this
  // much (0.1): the plant is greener than grey, not the greener half of a grey room's noise.
  double min_plant_index = 0.1;
  // The border model counts only when the plant class's mean colour distance exceeds the
  // background's by this much (rgb in [0, 1], 0.1).
  double min_border_contrast = 0.1;
  // Border model: the threshold is at most the border's own distances' median + this many robust
  // standard deviations (1.4826 · MAD), so a plain backdrop keeps faint plant pixels; 0: Otsu
  // alone (4).
  double border_noise_k = 4.0;
  // "best": when the border's noise floor (above) is at most this colour distance, the backdrop
  // is plain and the border model is taken before the colour index (0.2).
  double plain_border_level = 0.2;
  // Pixels darker than this mean intensity (in [0, 1]) are background for the colour index
  // (their chromaticity is noise) (0.04).
  double dark_level = 0.04;
  // Width of the image border that models the background, as a fraction of the shorter side (0.03).
  double border_fraction = 0.03;
  // Move Otsu's threshold to the midpoint of the two class means (Ridler–Calvard), so that an
  // edge pixel is plant when the plant covers more than half of it (true).
  bool midpoint_threshold = true;
  // Radius in pixels of the morphological closing of the clean-up; 0: none (0: a closing joins
  // neighbouring stems and leaflets, which costs more IoU on synth and ROMI plants than it gains).
  int morph_radius_px = 0;
  // Connected plant regions smaller than this fraction of the image are dropped (0.0002).
  double min_component_fraction = 0.0002;
  // Hysteresis of the threshold, in [0, 0.95]: pixels above a weak threshold, this fraction of the
  // way from the threshold down to the background class mean, are plant too when their connected
  // region (8-neighbours) touches a plant pixel. It recovers thin or pale parts (stems, pods)
  // whose index is diluted by the backdrop they partly cover. 0: off (0).
  double hysteresis = 0.0;

  // The table behind IsValid, ToJson and UpdateFromJson.
  static const OptionTable<MaskOptions>& Table();
  // Ranges of every option; writes the first problem to `error`.
  bool IsValid(std::string* error = nullptr) const;
  // Every option under its key (stored in project.json and masks/masks.json).
  Json ToJson() const;
  // Overrides the options present in `j`; throws UserError naming `context` and the key.
  void UpdateFromJson(const Json& j, const std::string& context);
};

}  // namespace plantnerf::masks
