// Real projects in the protocol (protocol.h): AddRealProject, EvaluateRealProject — PSNR / SSIM
// and coverage / width within the scene (half of the held-out views calibrate) and across
// domains (the benchmark's reference plants calibrate).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/conformal/evaluate.h"
#include "core/conformal/residual_file.h"
#include "core/eval/protocol.h"
#include "core/eval/protocol_internal.h"
#include "core/project/project_files.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/json.h"

namespace plantnerf::eval {
namespace fs = std::filesystem;
namespace {

// Rays of each held-out view in the residual file, in file order (maps/uncertainty.json).
std::vector<int64_t> HeldoutViewRays(const fs::path& dir, std::string* note) {
  const fs::path path = project::ProjectLayout(dir).MapsIndexFile();
  std::vector<int64_t> rays;
  try {
    for (const project::MapsIndexView& v : project::ReadMapsIndex(project::ProjectLayout(dir)).HeldoutViews()) {
      rays.push_back(v.width * v.height);
    }
  } catch (const std::exception& e) {
    *note = fmt::format("{}: {}", path.string(), e.what());
    rays.clear();
  }
  return rays;
}

// The rays [begin, end) of `r` appended to `out`.
void AppendRays(const conformal::PlantResiduals& r, int64_t begin, int64_t end,
                conformal::PlantResiduals* out) {
  out->error.insert(out->error.end(), r.error.begin() + begin, r.error.begin() + end);
  out->u_al.insert(out->u_al.end(), r.u_al.begin() + begin, r.u_al.begin() + end);
  out->u_ep.insert(out->u_ep.end(), r.u_ep.begin() + begin, r.u_ep.begin() + end);
}

// Conformal and uncalibrated MC-Dropout: calibrated on `calibration`, tested on `test`.
void Calibrate(const std::vector<conformal::PlantResiduals>& calibration,
               const conformal::PlantResiduals& test, const ProtocolOptions& options,
               RealCalibration* out) {
  std::vector<conformal::IntervalMethod> methods;
  for (const auto& m : conformal::StandardMethods()) {
    if (m.name == "conformal" || m.name == "mc_dropout") methods.push_back(m);
  }
  conformal::CoverageOptions cov;
  cov.alphas = options.alphas;
  cov.epsilon = options.epsilon;
  for (const auto& c : calibration) out->calibration_rays += static_cast<int64_t>(c.size());
  out->test_rays = static_cast<int64_t>(test.size());
  for (const auto& ev : conformal::EvaluateMethods(calibration, {test}, cov, methods)) {
    out->methods.push_back(MetricsOf(ev));
  }
}

}  // namespace

void AddRealProject(Benchmark* bench, const fs::path& dir) {
  RequireDirectory(dir, "real project");
  std::error_code ec;
  if (!fs::is_regular_file(conformal::ResidualFilePath(dir), ec)) {
    throw UserError(dir.string(), "the real project has no maps/residuals.bin", "",
                    "a project after `plantnerf uncertainty`");
  }
  BenchmarkPlant p;
  fs::path folder = dir.filename().empty() ? dir.parent_path() : dir;
  p.name = folder.filename().string();
  p.dir = dir;
  p.role = "real";
  p.fields = Json::object();
  p.has_residuals = true;
  for (const BenchmarkPlant& other : bench->real) {
    if (other.name == p.name) {
      throw UserError(dir.string(), "two real projects have the same folder name", p.name,
                      "distinct names");
    }
  }
  bench->real.push_back(std::move(p));
}

RealPlantResult EvaluateRealProject(const BenchmarkPlant& plant,
                                    const std::vector<conformal::PlantResiduals>& calibration,
                                    const ProtocolOptions& options) {
  RealPlantResult r;
  r.name = plant.name;
  r.dir = plant.dir;
  r.quality = ReadPlantQuality(plant.dir, options.compute_ssim);
  const conformal::PlantResiduals res = conformal::ReadPlantResiduals(plant.dir);
  r.rays = static_cast<int64_t>(res.size());

  // (a) Within the scene: held-out views 1st, 3rd, … calibrate; 2nd, 4th, … are tested.
  std::string note;
  const std::vector<int64_t> view_rays = HeldoutViewRays(plant.dir, &note);
  r.heldout_views = static_cast<int>(view_rays.size());
  int64_t total = 0;
  for (int64_t n : view_rays) total += n;
  r.within.description = fmt::format(
      "{} held-out views: views 1, 3, … ({}) calibrate, views 2, 4, … ({}) are tested",
      view_rays.size(), (view_rays.size() + 1) / 2, view_rays.size() / 2);
  if (!note.empty()) {
    r.within.note = note;
  } else if (total != r.rays) {
    r.within.note = fmt::format("the maps index lists {} held-out pixels, the residual file "
                                "has {} rays: cannot split by view", total, r.rays);
  } else if (view_rays.size() < 2) {
    r.within.note = "fewer than 2 held-out views: no within-scene split";
  } else {
    conformal::PlantResiduals cal, test;
    cal.plant = plant.name + " (calibration views)";
    test.plant = plant.name + " (test views)";
    int64_t begin = 0;
    for (size_t v = 0; v < view_rays.size(); ++v) {
      AppendRays(res, begin, begin + view_rays[v], v % 2 == 0 ? &cal : &test);
      begin += view_rays[v];
    }
    Calibrate({cal}, test, options, &r.within);
  }

  // (b) Across domains: the benchmark's reference plants calibrate, every held-out ray is tested.
  r.cross.description = fmt::format("{} synth benchmark plants (reference configuration) calibrate, "
                                    "all held-out rays are tested", calibration.size());
  if (calibration.empty()) {
    r.cross.note = "no benchmark plant with residuals to calibrate on";
  } else {
    Calibrate(calibration, res, options, &r.cross);
  }
  return r;
}

}  // namespace plantnerf::eval
