// A description of a dataset for people (the `plantnerf info` text, the viewer's dataset panel)
// and for machines (the same as JSON).
#pragma once

#include <optional>
#include <string>

#include "core/geometry/circle_fit.h"
#include "core/io/dataset.h"
#include "core/util/json.h"

namespace plantnerf {

struct DatasetSummary {
  std::string format, convention, units;
  // Provenance from the reader (Dataset fields of the same names; "" when the format says none).
  std::string layout, layout_note, pose_source, units_source, bounds_source;
  std::string root;
  int num_frames = 0;
  int num_points = 0;
  std::vector<Camera> cameras;
  std::vector<int> frames_per_camera;
  AlignedBox bounds;
  LookAtSummary look_at;
  std::optional<Circle3> orbit;  // circle fitted to the camera centres (nullopt if degenerate)
  double mean_center_spacing = 0;  // mean distance between consecutive camera centres
};

DatasetSummary SummarizeDataset(const Dataset& dataset);

// JSON with keys format, convention, units, layout, layout_note, pose_source, units_source,
// bounds_source (each "" when unknown), root, num_frames, num_cameras, cameras[] (model, width,
// height, fx, fy, cx, cy, k1, k2, p1, p2, fov_x_deg, fov_y_deg, num_frames), resolution ("WxH" of
// camera 0), num_points, bounds {min, max, size}, look_at {ok, point, mean_distance,
// rms_axis_distance, max_axis_distance}, orbit {ok, center, normal, radius, rms_radial_residual,
// rms_plane_residual}, mean_center_spacing.
Json DatasetSummaryJson(const DatasetSummary& summary);

// Several aligned lines, ending with a newline.
std::string DatasetSummaryText(const DatasetSummary& summary);

}  // namespace plantnerf
