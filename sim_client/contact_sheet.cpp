#include "contact_sheet.h"

#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace slv::sim {
namespace {

constexpr int kGap = 2;           // pixels between tiles
constexpr int kLabelHeight = 14;  // under each tile, for its step number
constexpr int kTitleHeight = 20;
const cv::Scalar kBackground(40, 40, 40), kText(230, 230, 230);

void put_text(cv::Mat& sheet, const std::string& text, cv::Point at, double size) {
  cv::putText(sheet, text, at, cv::FONT_HERSHEY_SIMPLEX, size, kText, 1, cv::LINE_AA);
}

}  // namespace

Image contact_sheet(const std::vector<Image>& frames, const SheetOptions& o) {
  if (frames.empty()) throw std::invalid_argument("contact sheet: no frames");
  if (o.every < 1 || o.columns < 1 || o.columns > 1000 || o.scale < 1 || o.scale > 16)
    throw std::invalid_argument("contact sheet: every >= 1, columns 1..1000, scale 1..16");
  if (!o.labels.empty() && o.labels.size() != frames.size())
    throw std::invalid_argument("contact sheet: one label per frame");
  const int w = frames[0].width, h = frames[0].height;
  for (const Image& f : frames) {
    if (f.width != w || f.height != h || f.rgb.size() != size_t(3) * w * h)
      throw std::invalid_argument("contact sheet: the frames differ in size");
  }
  std::vector<int> shown;
  for (int i = 0; i < int(frames.size()); i += o.every) shown.push_back(i);
  if (shown.back() != int(frames.size()) - 1) shown.push_back(int(frames.size()) - 1);

  const int tile_w = w * o.scale, tile_h = h * o.scale;
  const int columns = std::min<int>(o.columns, shown.size());
  const int rows = (int(shown.size()) + columns - 1) / columns;
  const int title = o.title.empty() ? 0 : kTitleHeight;
  cv::Mat sheet(title + rows * (tile_h + kLabelHeight + kGap) + kGap,
                columns * (tile_w + kGap) + kGap, CV_8UC3, kBackground);
  if (title) put_text(sheet, o.title, {kGap + 2, kTitleHeight - 6}, 0.45);
  for (size_t k = 0; k < shown.size(); ++k) {
    const Image& f = frames[shown[k]];
    const cv::Mat frame(h, w, CV_8UC3, const_cast<uint8_t*>(f.rgb.data()));
    const int x = kGap + int(k % columns) * (tile_w + kGap);
    const int y = title + kGap + int(k / columns) * (tile_h + kLabelHeight + kGap);
    cv::resize(frame, sheet(cv::Rect(x, y, tile_w, tile_h)), {tile_w, tile_h}, 0, 0,
               cv::INTER_NEAREST);
    const std::string label =
        o.labels.empty() ? std::to_string(shown[k]) : o.labels[size_t(shown[k])];
    put_text(sheet, label, {x + 1, y + tile_h + kLabelHeight - 3}, 0.35);
  }
  Image out{sheet.cols, sheet.rows, {}};
  out.rgb.assign(sheet.data, sheet.data + sheet.total() * 3);  // the Mat is continuous, RGB order
  return out;
}

Image mask_sheet(const MaskPrediction& p, int scale, const std::string& title) {
  Image regions{p.image.width, p.image.height, std::vector<uint8_t>(p.image.rgb.size(), 0)};
  for (size_t r = 0; r < p.regions.size(); ++r) {
    const bool chosen = int(r) == p.region_b || int(r) == p.region_c;
    const Region& region = p.regions[r].region;
    for (size_t i = 0; i < region.mask.size(); ++i) {
      if (!region.mask[i]) continue;
      for (size_t c = 0; c < 3; ++c)
        regions.rgb[3 * i + c] = uint8_t(region.mean_rgb[c] * (chosen ? 1.0 : 0.4));
    }
  }
  SheetOptions o;
  o.every = 1;
  o.scale = scale;
  o.title = title;
  o.labels = {"image", "regions", "(i-b)", "(i-c)"};
  return contact_sheet({p.image, regions, p.masked_b, p.masked_c}, o);
}

}  // namespace slv::sim
