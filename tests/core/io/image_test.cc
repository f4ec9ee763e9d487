#include "core/io/image.h"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "core/geometry/camera.h"
#include "core/util/file.h"
#include "tests/testing.h"

namespace plantnerf {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

Image Gradient(int w, int h, int c) {
  Image img(w, h, c);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < c; ++k) img.at(x, y, k) = float((x * 7 + y * 13 + k * 50) % 256) / 255.0f;
  return img;
}

TEST(Image, PngRoundTripIsExactFor8BitValues) {
  TempDir tmp;
  for (int c : {1, 3, 4}) {
    const Image img = Gradient(17, 9, c);
    const fs::path p = tmp / ("g" + std::to_string(c) + ".png");
    SaveImage(p, img);
    const Image back = LoadImage(p);
    ASSERT_EQ(back.width, 17);
    ASSERT_EQ(back.height, 9);
    ASSERT_EQ(back.channels, c);
    for (size_t i = 0; i < img.pixels.size(); ++i) ASSERT_NEAR(back.pixels[i], img.pixels[i], 1e-6);
  }
}

TEST(Image, ChannelOrderIsRgb) {
  TempDir tmp;
  Image red(2, 2, 3);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) red.at(x, y, 0) = 1.0f;
  SaveImage(tmp / "red.png", red);
  // OpenCV reads BGR: red is the last channel.
  const cv::Mat m = cv::imread((tmp / "red.png").string());
  EXPECT_EQ(m.at<cv::Vec3b>(0, 0)[2], 255);
  EXPECT_EQ(m.at<cv::Vec3b>(0, 0)[0], 0);
  EXPECT_FLOAT_EQ(LoadImage(tmp / "red.png").at(1, 1, 0), 1.0f);
}

TEST(Image, JpegIsClose) {
  TempDir tmp;
  Image img(32, 16, 3);
  for (auto& v : img.pixels) v = 0.5f;
  SaveImage(tmp / "a.jpg", img);
  const Image back = LoadImage(tmp / "a.jpg");
  EXPECT_EQ(back.width, 32);
  for (float v : back.pixels) EXPECT_NEAR(v, 0.5f, 0.02f);
}

TEST(Image, FloatFormatsKeepValuesExactly) {
  TempDir tmp;
  Image img(5, 4, 3);
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = -0.25f + 1.37f * float(i) / 7.0f;
  for (const char* name : {"f.tiff", "f.tif", "f.exr"}) {
    SaveImage(tmp / name, img);
    const Image back = LoadImage(tmp / name);
    ASSERT_EQ(back.channels, 3) << name;
    for (size_t i = 0; i < img.pixels.size(); ++i) ASSERT_EQ(back.pixels[i], img.pixels[i]) << name;
  }
}

TEST(Image, SixteenBitIsNormalised) {
  TempDir tmp;
  cv::Mat m(3, 4, CV_16UC1, cv::Scalar(65535));
  m.at<uint16_t>(0, 0) = 32768;
  cv::imwrite((tmp / "a16.png").string(), m);
  const Image img = LoadImage(tmp / "a16.png");
  EXPECT_EQ(img.channels, 1);
  EXPECT_NEAR(img.at(0, 0, 0), 32768.0f / 65535.0f, 1e-7);
  EXPECT_FLOAT_EQ(img.at(1, 0, 0), 1.0f);
}

TEST(Image, DownscaleMatchesScaledCamera) {
  TempDir tmp;
  const Image img = Gradient(101, 50, 3);
  SaveImage(tmp / "g.png", img);
  for (int d : {2, 3, 4}) {
    const Image small = LoadImage(tmp / "g.png", d);
    const Camera cam = Camera::Pinhole(101, 50, 80, 80, 50.5, 25).Scaled(1.0 / d);
    EXPECT_EQ(small.width, cam.width) << d;
    EXPECT_EQ(small.height, cam.height) << d;
    EXPECT_EQ(DownscaleImage(img, d).width, cam.width);
  }
  // Area averaging: a 2x downscale of a 2x2 block is its mean.
  Image block(2, 2, 1);
  block.pixels = {0.0f, 1.0f, 0.5f, 0.5f};
  EXPECT_NEAR(DownscaleImage(block, 2).pixels[0], 0.5f, 1e-6);
}

TEST(Image, ReadImageSizeFromHeaders) {
  TempDir tmp;
  SaveImage(tmp / "a.png", Gradient(37, 21, 3));
  SaveImage(tmp / "a.jpg", Gradient(37, 21, 3));
  SaveImage(tmp / "a.tiff", Gradient(37, 21, 3));
  for (const char* n : {"a.png", "a.jpg", "a.tiff"}) {
    EXPECT_EQ(ReadImageSize(tmp / n), (ImageSize{37, 21})) << n;
  }
  auto data = testing::SharedDataDir();
  if (data && fs::exists(*data / "instant-ngp-fox/images/0001.jpg")) {
    // The real JPEG's header agrees with a full decode (EXIF orientation ignored).
    const fs::path fox = *data / "instant-ngp-fox/images/0001.jpg";
    const ImageSize s = ReadImageSize(fox);
    const cv::Mat m = cv::imread(fox.string(), cv::IMREAD_COLOR | cv::IMREAD_IGNORE_ORIENTATION);
    EXPECT_EQ(s.width, m.cols);
    EXPECT_EQ(s.height, m.rows);
    EXPECT_EQ(s, (ImageSize{1080, 1920}));
  }
}

TEST(Image, SaveIsAtomicAndKeepsNoTempFiles) {
  TempDir tmp;
  SaveImage(tmp / "out/x.png", Gradient(4, 4, 3));
  EXPECT_EQ(testing::ListFiles(tmp.path()), std::vector<std::string>{"out/x.png"});
}

TEST(Image, SaveRejectsUnknownExtensionAndEmptyImage) {
  TempDir tmp;
  EXPECT_THROW(SaveImage(tmp / "x.bmpx", Gradient(4, 4, 3)), UserError);
  EXPECT_THROW(SaveImage(tmp / "x.png", Image()), UserError);
  EXPECT_TRUE(testing::ListFiles(tmp.path()).empty());
}

}  // namespace
}  // namespace plantnerf
