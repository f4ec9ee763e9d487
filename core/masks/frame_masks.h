// One plant mask per frame of a dataset: the masks the dataset gives (a masks folder, image
// alpha, nerfstudio mask_path, ROMI mask filesets), checked against their images, and automatic
// segmentation (segmentation.h) for the frames without a usable one; then the masks folder
// (<stem>.png, 8-bit, 255 = plant) and its index masks.json.
//
// Bad input, each with a message naming the file, the value and what was expected:
//  * a given mask of another size than its image: UserError naming both sizes (nothing written);
//  * a given mask with no plant pixel, or all plant: a warning; that frame is segmented
//    automatically instead;
//  * masks for some frames only: a warning saying how many; the others are segmented;
//  * segmentation "given" with no masks at all: UserError listing where masks are looked for;
//  * automatic segmentation finds (almost) no plant in every frame: a warning "no plant found";
//    the dataset then gets no masks (source "none").
#pragma once

#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "core/io/dataset.h"
#include "core/io/mask_io.h"
#include "core/masks/mask_options.h"
#include "core/util/json.h"

namespace plantnerf::masks {

// Where a frame's mask file goes, from its stem (a project: ProjectLayout::MaskFile).
using MaskFileFn = std::function<std::filesystem::path(const std::string& stem)>;

// Where one frame's mask came from and what it holds.
struct FrameMaskRecord {
  std::string frame;            // DatasetFrame::name
  std::string stem;             // the image file's stem: the mask's file name without .png
  // "given" (a masks folder: beside the images or --masks), "alpha", "nerfstudio", "romi",
  // "auto" or "none" (no mask for this frame)
  std::string source;
  std::string method;           // auto: "exg", "exg_exr", "border"; given: the file it came from
  double plant_fraction = 0;    // fraction of plant pixels in the frame's mask
  std::string note;             // why the frame fell back (empty mask, all plant, …)
  std::filesystem::path given_path;  // the given mask file used (empty: auto, alpha or none)
};

// What the masks step did (masks/masks.json, project.json).
struct MaskSetSummary {
  std::string segmentation;     // the option: auto, given or none
  std::string source;           // overall: the one source of every masked frame, "mixed" or "none"
  int num_frames = 0;           // frames in the dataset
  int num_given = 0;            // frames with a usable given mask (folder, alpha, nerfstudio, romi)
  int num_auto = 0;             // frames segmented automatically
  int num_none = 0;             // frames without a mask
  std::vector<std::string> warnings;     // each warning, as logged
  std::vector<FrameMaskRecord> frames;   // one per dataset frame, in order
  Json options;                 // MaskOptions::ToJson()

  // Every field ("frames" as an array of records).
  Json ToJson() const;
  // A few lines for the CLI: counts, source, mean plant fraction, the warnings.
  std::string BriefReport() const;
};

// The masks of a dataset, one per frame (an empty Mask: none for that frame).
struct MaskSet {
  std::vector<Mask> masks;
  MaskSetSummary summary;
};

// Computes every frame's mask (see the file comment). Given masks at a path in `ignore_files`
// are not taken as given (a project's earlier automatic masks: OwnMaskFiles); options.masks_dir
// overrides the dataset's masks. `num_threads` ≤ 0: all cores. Throws UserError for invalid
// options or the errors above; logs each warning.
MaskSet ComputeMasks(const Dataset& dataset, const MaskOptions& options,
                     const std::set<std::filesystem::path>& ignore_files = {}, int num_threads = 0);

// The mask files an earlier WriteMaskSet made itself (frames recorded as "auto" or "alpha" in
// `index_file`), as mask_file(stem); empty when there is no index. They are never given masks,
// and are the only files a rewrite deletes.
std::set<std::filesystem::path> OwnMaskFiles(const std::filesystem::path& index_file,
                                             const MaskFileFn& mask_file);

// Writes the masks: each frame's mask to mask_file(stem) through a temp file renamed into place
// (a given mask that already is that file is left as it is), then `index_file` (the summary's
// ToJson). The earlier index is removed first, and the files it made itself (OwnMaskFiles) that
// are no longer masks are deleted; a user's files are never deleted or overwritten by another
// frame's mask. A folder with an index is always complete.
void WriteMaskSet(const MaskSet& set, const MaskFileFn& mask_file,
                  const std::filesystem::path& index_file);

}  // namespace plantnerf::masks
