// Real data: ROMI's virtual Arabidopsis ships exact (anti-aliased) organ masks. The reader takes the inverted
// `background` channel as each frame's mask; it must equal the union of the organ channels, and
// the automatic segmentation of the rgb image must reach IoU ≥ 0.9 against it. Skipped when
// ../shared/data is absent.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/io/dataset.h"
#include "core/io/mask_io.h"
#include "core/masks/frame_masks.h"
#include "core/masks/segmentation.h"
#include "tests/testing.h"

namespace plantnerf::masks {
namespace {
namespace fs = std::filesystem;

// The organ channels are soft coverages (anti-aliased); the plant is where any of them is non-zero.
Mask OrganUnion(const fs::path& images, const std::string& shot) {
  cv::Mat sum;
  for (const char* organ : {"leaf", "stem", "flower", "fruit", "pedicel"}) {
    cv::Mat m = cv::imread((images / (shot + "_" + organ + ".png")).string(), cv::IMREAD_GRAYSCALE);
    m.convertTo(m, CV_32F);
    sum = sum.empty() ? m : sum + m;
  }
  Mask out(sum.cols, sum.rows);
  for (int y = 0; y < sum.rows; ++y) {
    for (int x = 0; x < sum.cols; ++x) out.pixels[y * sum.cols + x] = sum.at<float>(y, x) > 0.0f ? 255 : 0;
  }
  return out;
}

TEST(RomiVirtual, BackgroundChannelIsTheOrganUnionAndAutoMatchesIt) {
  PLANTNERF_SHARED_DATA_OR_SKIP(scan, "romi-arabidopsis-virtual");
  const Dataset d = LoadDataset(scan);
  ASSERT_EQ(d.frames.size(), 18u);
  for (size_t i : {0u, 6u, 12u}) {
    const DatasetFrame& f = d.frames[i];
    ASSERT_FALSE(f.mask_path.empty()) << f.name;
    EXPECT_TRUE(f.mask_marks_background);
    const Mask given = LoadMaskFile(f.mask_path, f.mask_marks_background);
    const std::string shot = f.name.substr(0, f.name.rfind('_'));
    const Mask organs = OrganUnion(scan / "images", shot);
    EXPECT_GE(MaskIoU(given, organs), 0.99) << f.name;
    const SegmentationResult r =
        SegmentImage(cv::imread(f.image_path.string(), cv::IMREAD_COLOR), MaskOptions());
    EXPECT_GE(MaskIoU(r.mask, organs), 0.9) << f.name << " " << r.method << " " << r.note;
  }
}

TEST(RomiVirtual, ComputeMasksTakesTheScansMasks) {
  PLANTNERF_SHARED_DATA_OR_SKIP(scan, "romi-arabidopsis-virtual");
  Dataset d = LoadDataset(scan);
  d.frames.resize(2);
  const MaskSet set = ComputeMasks(d, MaskOptions(), {}, 1);
  EXPECT_EQ(set.summary.source, "romi");
  EXPECT_EQ(set.summary.num_given, 2);
  EXPECT_GT(set.summary.frames[0].plant_fraction, 0.001);
}

}  // namespace
}  // namespace plantnerf::masks
