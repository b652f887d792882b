// A frame drawn with OpenCV (whose colours are B, G, R) as PNG bytes: the synthetic camera frames
// that the HTTP tests and bench_server send to slv-server.
#pragma once

#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "perception/image.h"

namespace slv {

inline std::string bgr_png(const cv::Mat& bgr) {
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  const std::vector<uint8_t> bytes =
      encode_png(Image{rgb.cols, rgb.rows, {rgb.data, rgb.data + rgb.total() * 3}});
  return {bytes.begin(), bytes.end()};
}

}  // namespace slv
