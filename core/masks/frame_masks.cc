#include "core/masks/frame_masks.h"

#include <fmt/format.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <set>

#include "core/io/image.h"
#include "core/masks/segmentation.h"
#include "core/util/check.h"
#include "core/util/file.h"
#include "core/util/logging.h"
#include "core/util/threads.h"

namespace plantnerf::masks {
namespace fs = std::filesystem;
namespace {

// A given mask with more plant than this is "all plant" (it masks nothing out).
constexpr double kAllPlantFraction = 0.999;

// True when `path` lies below `dir`.
bool IsInside(const fs::path& path, const fs::path& dir) {
  if (dir.empty() || path.empty()) return false;
  const fs::path rel = fs::absolute(path).lexically_normal().lexically_relative(
      fs::absolute(dir).lexically_normal());
  return !rel.empty() && *rel.begin() != "..";
}

// The frame's image as 8-bit BGR(A), decoded as stored.
cv::Mat ReadImage8(const fs::path& path) {
  (void)ReadImageSize(path);  // refuses missing files and decompression bombs with a UserError
  cv::Mat mat = cv::imread(path.string(), cv::IMREAD_UNCHANGED | cv::IMREAD_IGNORE_ORIENTATION);
  if (mat.empty()) throw UserError(path.string(), "cannot decode image");
  if (mat.depth() != CV_8U) {
    const double scale = mat.depth() == CV_16U ? 255.0 / 65535.0
                         : (mat.depth() == CV_32F || mat.depth() == CV_64F) ? 255.0 : 1.0;
    cv::Mat eight;
    mat.convertTo(eight, CV_8U, scale);
    mat = eight;
  }
  if (mat.channels() == 1) cv::cvtColor(mat, mat, cv::COLOR_GRAY2BGR);
  return mat;
}

// "" when the given mask is usable, else why not (the frame falls back to automatic).
std::string JudgeGiven(const Mask& mask, const fs::path& path) {
  const double fraction = PlantFraction(mask);
  if (fraction <= 0) {
    return fmt::format("{}: empty mask (no plant pixel); segmenting this frame automatically",
                       path.string());
  }
  if (fraction > kAllPlantFraction) {
    return fmt::format("{}: the mask is all plant ({:.2f} % of the pixels), it masks nothing "
                       "out; segmenting this frame automatically",
                       path.string(), 100.0 * fraction);
  }
  return "";
}

struct GivenMask {
  fs::path path;
  bool marks_background = false;
  std::string source;  // given, nerfstudio, romi
};

}  // namespace

Json MaskSetSummary::ToJson() const {
  Json frames_json = Json::array();
  for (const FrameMaskRecord& f : frames) {
    Json j = {{"frame", f.frame}, {"stem", f.stem}, {"source", f.source}, {"method", f.method},
              {"plant_fraction", f.plant_fraction}};
    if (!f.note.empty()) j["note"] = f.note;
    if (!f.given_path.empty()) j["file"] = f.given_path.generic_string();
    frames_json.push_back(std::move(j));
  }
  return {{"format", "plantnerf masks 1"}, {"segmentation", segmentation}, {"source", source},
          {"num_frames", num_frames},      {"num_given", num_given},       {"num_auto", num_auto},
          {"num_none", num_none},          {"warnings", warnings},         {"options", options},
          {"frames", frames_json}};
}

std::string MaskSetSummary::BriefReport() const {
  double sum = 0;
  int masked = 0;
  for (const FrameMaskRecord& f : frames) {
    if (f.source == "none") continue;
    sum += f.plant_fraction;
    ++masked;
  }
  std::string out = fmt::format(
      "masks: {} of {} frames (source {}: {} given, {} automatic, {} none); mean plant fraction "
      "{:.2f} %",
      masked, num_frames, source, num_given, num_auto, num_none,
      masked > 0 ? 100.0 * sum / masked : 0.0);
  for (const std::string& w : warnings) out += "\nwarning: " + w;
  return out;
}

MaskSet ComputeMasks(const Dataset& dataset, const MaskOptions& options,
                     const std::set<fs::path>& ignore_files, int num_threads) {
  std::set<fs::path> ignore;
  for (const fs::path& p : ignore_files) ignore.insert(fs::absolute(p).lexically_normal());
  std::string error;
  if (!options.IsValid(&error)) throw UserError("mask options", error);
  const size_t n = dataset.frames.size();
  MaskSet set;
  MaskSetSummary& s = set.summary;
  s.segmentation = options.segmentation;
  s.options = options.ToJson();
  s.num_frames = static_cast<int>(n);
  set.masks.resize(n);
  s.frames.resize(n);
  for (size_t i = 0; i < n; ++i) {
    s.frames[i].frame = dataset.frames[i].name;
    s.frames[i].stem = dataset.frames[i].image_path.stem().string();
    s.frames[i].source = "none";
  }
  if (options.segmentation == "none") {
    s.source = "none";
    s.num_none = static_cast<int>(n);
    return set;
  }

  // The given masks: --masks overrides the dataset's own.
  std::vector<GivenMask> given(n);
  for (size_t i = 0; i < n; ++i) {
    const DatasetFrame& f = dataset.frames[i];
    if (f.mask_path.empty() || ignore.contains(fs::absolute(f.mask_path).lexically_normal())) {
      continue;
    }
    given[i].path = f.mask_path;
    given[i].marks_background = f.mask_marks_background;
    given[i].source = dataset.source_format == "romi" ? "romi"
                      : dataset.source_format == "transforms.json" &&
                              !IsInside(f.mask_path, DefaultMaskFolder(f.image_path))
                          ? "nerfstudio"
                          : "given";
  }
  if (!options.masks_dir.empty()) {
    RequireDirectory(options.masks_dir, "--masks folder");
    int found = 0;
    for (size_t i = 0; i < n; ++i) {
      const fs::path p = FindMaskFile(options.masks_dir, dataset.frames[i].image_path.filename());
      if (p.empty()) continue;
      given[i] = {p, false, "given"};
      ++found;
    }
    if (found == 0) {
      throw UserError(options.masks_dir.string(), "no mask matches any frame",
                      fmt::format("the first frame's image is {}",
                                  dataset.frames.front().image_path.filename().string()),
                      "mask files named after the images (<stem>.png, any image extension, "
                      "<image name>.png or <stem>_mask.png)");
    }
  }

  // Every frame's mask, in parallel; warnings are kept per frame and logged in order.
  std::vector<std::string> frame_warning(n);
  std::vector<SegmentationResult> autos(n);
  std::vector<char> is_auto(n, 0), had_given(n, 0);
  ThreadPool pool(num_threads);
  pool.ParallelFor(0, static_cast<int64_t>(n), [&](int64_t begin, int64_t end, int) {
    for (int64_t i = begin; i < end; ++i) {
      const DatasetFrame& f = dataset.frames[i];
      FrameMaskRecord& rec = s.frames[i];
      if (!given[i].path.empty()) {
        had_given[i] = 1;
        Mask mask = LoadMaskFile(given[i].path, given[i].marks_background);
        const ImageSize size = ReadImageSize(f.image_path);
        if (mask.width != size.width || mask.height != size.height) {
          throw UserError(given[i].path.string(), "mask size does not match its image",
                          fmt::format("{}x{}", mask.width, mask.height),
                          fmt::format("{}x{}, the size of {}", size.width, size.height,
                                      f.image_path.string()));
        }
        const std::string why = JudgeGiven(mask, given[i].path);
        if (why.empty()) {
          rec.source = given[i].source;
          rec.method = given[i].marks_background ? "inverted background mask" : "mask file";
          rec.given_path = given[i].path;
          rec.plant_fraction = PlantFraction(mask);
          set.masks[i] = std::move(mask);
          continue;
        }
        frame_warning[i] = why;
        rec.note = why;
      }
      const cv::Mat image = ReadImage8(f.image_path);
      if (given[i].path.empty() && image.channels() == 4) {
        if (std::optional<Mask> alpha = MaskFromImageAlpha(f.image_path)) {
          had_given[i] = 1;
          const std::string why = JudgeGiven(*alpha, f.image_path);
          if (why.empty()) {
            rec.source = "alpha";
            rec.method = "alpha > 0.5";
            rec.plant_fraction = PlantFraction(*alpha);
            set.masks[i] = std::move(*alpha);
            continue;
          }
          frame_warning[i] = why + " (alpha channel)";
          rec.note = frame_warning[i];
        }
      }
      autos[i] = SegmentImage(image, options);
      is_auto[i] = 1;
    }
  });

  int with_given = 0;
  for (size_t i = 0; i < n; ++i) with_given += had_given[i];
  if (options.segmentation == "given" && with_given == 0) {
    throw UserError(dataset.root.string().empty() ? "dataset" : dataset.root.string(),
                    "--segmentation given, but no frame has a mask", "",
                    "a masks/ folder beside the images, --masks DIR, RGBA images, transforms.json "
                    "mask_path or a ROMI masks fileset");
  }
  for (size_t i = 0; i < n; ++i) {
    if (!frame_warning[i].empty()) s.warnings.push_back(frame_warning[i]);
  }
  if (with_given > 0 && with_given < static_cast<int>(n)) {
    s.warnings.push_back(fmt::format(
        "masks were given for {} of {} frames only; the other {} are segmented automatically",
        with_given, n, n - with_given));
  }
  bool any_plant = false;
  for (size_t i = 0; i < n; ++i) {
    if (!set.masks[i].empty() || (is_auto[i] && autos[i].method != "none")) any_plant = true;
  }
  if (!any_plant) {
    s.warnings.push_back(fmt::format(
        "no plant found: automatic segmentation finds less than {:.2g} % plant in every frame; "
        "continuing without masks",
        100.0 * options.min_plant_fraction));
  }
  std::set<std::string> sources;
  for (size_t i = 0; i < n; ++i) {
    FrameMaskRecord& rec = s.frames[i];
    if (is_auto[i]) {
      const SegmentationResult& a = autos[i];
      if (!any_plant || a.method == "none") {
        rec.source = "none";
        rec.method = "none";
        rec.note += (rec.note.empty() ? "" : "; ") + std::string("no plausible plant: ") + a.note;
      } else {
        rec.source = "auto";
        rec.method = a.method;
        rec.plant_fraction = a.plant_fraction;
        set.masks[i] = std::move(autos[i].mask);
      }
    }
    if (rec.source == "none") {
      ++s.num_none;
    } else {
      sources.insert(rec.source);
      ++(rec.source == "auto" ? s.num_auto : s.num_given);
    }
  }
  s.source = sources.empty() ? "none" : sources.size() == 1 ? *sources.begin() : "mixed";
  for (const std::string& w : s.warnings) LogWarning("{}", w);
  return set;
}

std::set<fs::path> OwnMaskFiles(const fs::path& index_file, const MaskFileFn& mask_file) {
  std::set<fs::path> own;
  std::error_code ec;
  if (!fs::is_regular_file(index_file, ec)) return own;
  Json j;
  try {
    j = ReadJsonFile(index_file);
  } catch (const UserError& e) {
    LogWarning("{}: unreadable masks index, ignored ({})", index_file.string(), e.what());
    return own;
  }
  if (!j.is_object() || !j.contains("frames") || !j.at("frames").is_array()) return own;
  for (const Json& f : j.at("frames")) {
    if (!f.is_object() || !f.contains("stem") || !f.at("stem").is_string()) continue;
    const std::string source = f.value("source", "");
    const std::string stem = f.at("stem").get<std::string>();
    if ((source == "auto" || source == "alpha") && !stem.empty() &&
        stem.find('/') == std::string::npos && stem != "." && stem != "..") {
      own.insert(fs::absolute(mask_file(stem)).lexically_normal());
    }
  }
  return own;
}

void WriteMaskSet(const MaskSet& set, const MaskFileFn& mask_file, const fs::path& index_file) {
  THROW_CHECK(set.masks.size() == set.summary.frames.size());
  const std::set<fs::path> own = OwnMaskFiles(index_file, mask_file);
  // Two frames with one stem would overwrite each other's mask.
  std::set<std::string> stems;
  for (size_t i = 0; i < set.masks.size(); ++i) {
    if (set.masks[i].empty()) continue;
    const FrameMaskRecord& f = set.summary.frames[i];
    if (!stems.insert(f.stem).second) {
      throw UserError(f.frame, "two frames have the same image file stem", f.stem,
                      "frames whose image file names differ (masks are named after them)");
    }
  }
  std::error_code ec;
  fs::remove(index_file, ec);  // no index while the folder is being rewritten
  std::set<fs::path> written;
  for (size_t i = 0; i < set.masks.size(); ++i) {
    if (set.masks[i].empty()) continue;
    const FrameMaskRecord& f = set.summary.frames[i];
    const fs::path path = fs::absolute(mask_file(f.stem)).lexically_normal();
    written.insert(path);
    if (!f.given_path.empty() && fs::absolute(f.given_path).lexically_normal() == path) continue;
    SaveMaskPng(path, set.masks[i]);
  }
  for (const fs::path& p : own) {
    if (!written.contains(p)) fs::remove(p, ec);
  }
  WriteJsonFile(index_file, set.summary.ToJson());
}

}  // namespace plantnerf::masks
