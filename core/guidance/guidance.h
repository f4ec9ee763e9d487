// Re-capture guidance (paper §6.4): where to film again, and why.
// Viewing directions around the plant are binned (azimuth × elevation about the up axis); each
// bin gets a virtual camera on a sphere around the plant centre (radius: the mean distance of the
// training cameras) looking at the centre; a ViewUncertaintyFn renders that view and returns its
// mean U_ep and U_al and, where it can, its coverage angle (view_coverage.h: how many degrees the
// view is from the nearest training camera that saw what it shows).
//
// Ranking (a deviation from the paper, which ranks by MC-Dropout U_ep): by default bins are ranked
// by the coverage angle, highest first, ties broken by MC U_ep; MC U_ep is kept and reported
// beside it. On a real trained field MC U_ep of the small colour head does not single out an
// unfilmed 90° sector (docs/results.md, "Guidance"); the coverage angle does. When the render
// function does not measure coverage (coverage_deg < 0 for some bin), or with
// rank_by = kMcDropout, bins are ranked by MC U_ep as in the paper.
// Advice per bin: high epistemic → "film more views from here" (the ranking score above
// epistemic_factor × its median over the bins and, for the coverage angle, above
// coverage_film_more_deg);
// high aleatoric → "improve light / move slower" (U_al above aleatoric_factor × the median).
//
// Bin frame: up = the given up axis; azimuth 0 = the world x axis projected onto the horizontal
// plane (world y when x is nearly vertical), azimuth grows counter-clockwise seen from above
// (right-handed about up); elevation 0 = horizontal through the plant centre, 90° = straight
// above.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/util/json.h"

namespace plantnerf::guidance {

// Mean uncertainty of one rendered view (over the pixels that see the plant).
struct ViewUncertainty {
  double mean_u_ep = 0.0;        // mean epistemic variance (MC dropout)
  double mean_u_al = 0.0;        // mean aleatoric variance
  double coverage_deg = -1.0;    // mean coverage angle θ in degrees; < 0: not measured
  double unseen_fraction = 0.0;  // fraction of the plant pixels no training camera sees
  int64_t plant_pixels = -1;     // pixels that see the plant (opacity ≥ min); < 0: not reported
};

// What the epistemic ranking uses.
enum class EpistemicScore {
  kCoverage,   // the coverage angle (ties: MC U_ep); MC U_ep when coverage is not measured
  kMcDropout,  // MC-Dropout U_ep (the paper)
};

// Renders the view of `camera` at `cam_from_world` and averages its uncertainty maps.
using ViewUncertaintyFn = std::function<ViewUncertainty(const Camera& camera, const Rigid3& cam_from_world)>;

// Options of ComputeGuidance.
struct GuidanceOptions {
  int azimuth_bins = 12;           // bins around the up axis (≥ 3)
  int elevation_bins = 3;          // bins in elevation (≥ 1)
  double min_elevation_deg = -10;  // lower edge of the lowest bin (> −90)
  double max_elevation_deg = 70;   // upper edge of the highest bin (< 90, > min)
  int image_size = 32;             // virtual views are image_size × image_size pixels (≥ 4)
  double horizontal_fov_deg = 50;  // virtual camera field of view, in (10, 150)
  double distance_scale = 1.0;     // virtual camera distance = this × mean training distance (> 0)
  EpistemicScore rank_by = EpistemicScore::kCoverage;  // the epistemic ranking's score
  double coverage_film_more_deg = 20;  // coverage ranking: "film more views" only above this θ, (0, 180)
  double epistemic_factor = 1.5;   // "film more views" when the score > factor × its median (> 0)
  double aleatoric_factor = 1.5;   // "improve light / move slower" when U_al > factor × median U_al
  int top_k = 3;                   // bins listed as recommendations (≥ 1)
  // Validates the options; writes what is wrong to `error`.
  bool IsValid(std::string* error) const;
};

// One direction bin.
struct GuidanceBin {
  int azimuth_index = 0;        // 0 … azimuth_bins − 1
  int elevation_index = 0;      // 0 … elevation_bins − 1
  double azimuth_deg = 0;       // bin centre
  double elevation_deg = 0;     // bin centre
  Eigen::Vector3d camera_center_in_world = Eigen::Vector3d::Zero();  // virtual camera
  Rigid3 cam_from_world;        // virtual camera pose (OpenCV axes)
  int training_cameras = 0;     // training cameras whose direction falls in this bin
  ViewUncertainty uncertainty;  // rendered
  double score = 0;             // the ranking score: coverage angle (degrees) or MC U_ep
  int rank = 0;                 // 1 = highest score
  bool film_more = false;       // score above its threshold (GuidanceOptions)
  bool improve_light = false;   // U_al > aleatoric_factor × median
  std::string advice;           // human-readable advice
};

// The scene the guidance is computed for.
struct GuidanceScene {
  Eigen::Vector3d plant_center_in_world = Eigen::Vector3d::Zero();  // what the cameras look at
  Eigen::Vector3d up_in_world = Eigen::Vector3d::UnitZ();          // unit up axis
  std::vector<Eigen::Vector3d> training_centers_in_world;          // existing cameras
  std::string units = "unknown";                                   // length unit of the world
};

// The result (guidance.json).
struct Guidance {
  std::vector<GuidanceBin> bins;   // azimuth fastest
  std::vector<int> ranking;        // bin indices, highest score first
  std::string ranking_score;       // "coverage_deg" or "u_ep": what `score` is
  double distance = 0;             // virtual camera distance
  double median_u_ep = 0, median_u_al = 0;
  double median_coverage_deg = -1;  // < 0: not measured
  int empty_views = 0;             // bins whose virtual view reported 0 plant pixels
  std::string message;             // one-line summary
  // guidance.json content.
  Json ToJson(const GuidanceScene& scene, const GuidanceOptions& options) const;
};

// The unit direction from the centre to the camera of (azimuth, elevation) in the bin frame.
Eigen::Vector3d BinDirection(const Eigen::Vector3d& up_in_world, double azimuth_deg, double elevation_deg);

// Azimuth (degrees in [0, 360)) and elevation (degrees) of a direction in the bin frame.
void DirectionAngles(const Eigen::Vector3d& up_in_world, const Eigen::Vector3d& direction,
                     double* azimuth_deg, double* elevation_deg);

// cam_from_world of a camera at `eye` looking at `target`, `up` pointing up in the image.
Rigid3 LookAtCamFromWorld(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                          const Eigen::Vector3d& up);

// The ranking's name for an option value ("coverage" / "mc").
std::string EpistemicScoreName(EpistemicScore score);
// Inverse of EpistemicScoreName; throws UserError naming the value and the choices.
EpistemicScore EpistemicScoreFromName(const std::string& name);

// Bins, renders and ranks. Needs at least one training camera (for the distance) unless
// scene.training_centers_in_world is empty and the caller scales distance_scale as an absolute
// distance. Throws UserError for invalid options.
Guidance ComputeGuidance(const GuidanceScene& scene, const GuidanceOptions& options,
                         const ViewUncertaintyFn& render);

}  // namespace plantnerf::guidance
