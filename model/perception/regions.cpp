#include "perception/regions.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace slv {
namespace {

// Union-find over pixel indices, with path halving.
struct DisjointSets {
  std::vector<int> parent;
  explicit DisjointSets(int n) : parent(size_t(n)) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int i) {
    while (parent[size_t(i)] != i) i = parent[size_t(i)] = parent[size_t(parent[size_t(i)])];
    return i;
  }
  void join(int a, int b) { parent[size_t(find(a))] = find(b); }
};

double hue_distance(double a, double b) {
  const double d = std::fabs(a - b);
  return std::min(d, 360 - d);
}

}  // namespace

std::vector<Region> propose_regions(const Image& image, const RegionOptions& o) {
  const int w = image.width, h = image.height;
  if (w < 1 || h < 1 || image.rgb.size() != size_t(3) * w * h)
    throw std::invalid_argument("propose_regions: pixel buffer does not match the size");
  const cv::Mat rgb(h, w, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat hsv;
  cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV_FULL);  // 8 bits each: hue 0..255 for 0..360 degrees

  const int n = w * h;
  std::vector<double> hue(static_cast<size_t>(n));
  std::vector<uint8_t> candidate(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const uint8_t* p = hsv.data + 3 * i;
    hue[size_t(i)] = p[0] * (360.0 / 256.0);
    candidate[size_t(i)] = p[1] >= o.min_saturation * 255 && p[2] >= o.min_value * 255;
  }
  DisjointSets sets(n);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      if (!candidate[size_t(i)]) continue;
      for (const int j : {x + 1 < w ? i + 1 : -1, y + 1 < h ? i + w : -1}) {
        if (j >= 0 && candidate[size_t(j)] &&
            hue_distance(hue[size_t(i)], hue[size_t(j)]) <= o.hue_tolerance)
          sets.join(i, j);
      }
    }
  }

  std::vector<int> region_of_root(static_cast<size_t>(n), -1);
  std::vector<Region> regions;
  for (int i = 0; i < n; ++i) {
    if (!candidate[size_t(i)]) continue;
    int& r = region_of_root[size_t(sets.find(i))];
    if (r < 0) {
      r = int(regions.size());
      Region fresh;
      fresh.left = w, fresh.top = h, fresh.right = -1, fresh.bottom = -1;
      fresh.mask.assign(size_t(n), 0);
      regions.push_back(std::move(fresh));
    }
    Region& region = regions[size_t(r)];
    const int x = i % w, y = i / w;
    region.pixels += 1;
    region.x += x + 0.5, region.y += y + 0.5;
    region.left = std::min(region.left, x), region.right = std::max(region.right, x);
    region.top = std::min(region.top, y), region.bottom = std::max(region.bottom, y);
    for (int c = 0; c < 3; ++c) region.mean_rgb[size_t(c)] += image.rgb[size_t(3 * i + c)];
    region.mask[size_t(i)] = 1;
  }
  const double max_pixels = o.max_area_fraction * n;
  std::vector<Region> kept;
  for (Region& r : regions) {
    if (r.pixels < o.min_pixels || r.pixels > max_pixels) continue;
    r.x /= r.pixels, r.y /= r.pixels;
    for (double& c : r.mean_rgb) c /= r.pixels;
    kept.push_back(std::move(r));
  }
  std::stable_sort(kept.begin(), kept.end(),
                   [](const Region& a, const Region& b) { return a.pixels > b.pixels; });
  return kept;
}

}  // namespace slv
