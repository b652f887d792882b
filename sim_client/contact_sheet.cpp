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
    put_text(sheet, std::to_string(shown[k]), {x + 1, y + tile_h + kLabelHeight - 3}, 0.35);
  }
  Image out{sheet.cols, sheet.rows, {}};
  out.rgb.assign(sheet.data, sheet.data + sheet.total() * 3);  // the Mat is continuous, RGB order
  return out;
}

}  // namespace slv::sim
