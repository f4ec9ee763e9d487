// Bridge frames for COLMAP: video frames the selection left out between two selected frames.
// Selected frames far apart on a low-texture orbit share too few features to register; the
// frames between them let the sequential matcher and the mapper walk from one to the next.
// They take part in structure from motion only: the pose stage writes the selected frames.
//
// The selected frames are <project>/frames/NNNNNN.<ext> (NNNNNN = source frame index, as
// plantnerf select writes them), the source video is selection.json's "source". Bridge frames
// are decoded into <workspace>/bridge/, and <workspace>/images/ links every frame COLMAP sees, so
// that names sort in video order (COLMAP's sequential matcher orders images by name).
#pragma once

#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace plantnerf {

// The frames COLMAP sees when bridge frames are added.
struct BridgeFrames {
  std::filesystem::path image_dir;   // <workspace>/images: links to every frame below
  std::vector<std::string> names;    // selected and bridge frames, in video order
  std::set<std::string> selected;    // the selected frames' names
  int num_bridge = 0;                // bridge frames added
};

// Adds up to `per_gap` bridge frames (evenly spaced) to each gap between consecutive selected
// frames, from the source video of `frames_dir`/selection.json. Returns nullopt (and logs why)
// when there is no selection.json, its source is not a video file that opens, the selected
// frames are not named by their source index, or no gap holds an unselected frame.
// `selected_names` are the images in `frames_dir`. Throws UserError when a frame cannot be
// written.
std::optional<BridgeFrames> PrepareBridgeFrames(const std::filesystem::path& frames_dir,
                                                const std::vector<std::string>& selected_names,
                                                const std::filesystem::path& workspace_dir,
                                                int per_gap);

}  // namespace plantnerf
